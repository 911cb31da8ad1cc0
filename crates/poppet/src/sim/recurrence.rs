//! Chatter sequences that recur. On a periodic motion every cycle's chatter starts from
//! nearly the same state, and summing it again costs most of the cycle. This module keeps
//! the sequences it has summed and, when a new one starts close to a kept one, takes the
//! result (every impact and the accumulation point) from the kept one's value and its first
//! derivatives with respect to the start.
//!
//! The derivatives are central differences of the chatter map itself, computed once the
//! motion has come back to within [`REACH`] (relative) of a start it has already visited,
//! so that a transient or a chaotic motion does not pay for them. A kept sequence is reused
//! only inside the box its differences probed, and only when the error estimate stays
//! within the chatter tolerance. The estimate adds to the kept sequence's own:
//! - the differences' error, the map's error estimates at the probes over twice the probe
//!   distance, times the distance moved;
//! - the linearisation's error, half the second differences times the distance squared.
//!
//! Sequences whose probes change shape (another number of impacts solved individually, or
//! another outcome) are marked and always summed afresh. A new sequence is kept only when the
//! reuses so far have paid for the probes of those kept before, so a motion that drifts
//! (never quite recurring) costs at most one set of probes more than summing afresh.

use super::chatter::{self, ImpactSink, Outcome, SeriesMemory};
use crate::model::ImpactingSystem;

/// Relative distance of the probes, and of the box in which a kept sequence is reused.
pub const REACH: f64 = 1e-7;
/// Sequences kept, and recent starts remembered, at most.
const CAPACITY: usize = 16;

/// The shape of a summed sequence: which outcome, how many impacts solved one by one.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    Complete(usize),
    Incomplete(usize),
}

/// A summed sequence laid out flat, times relative to its start: `[t_start, t_end, y_end…]`
/// then `[t, before…, after…]` for each impact solved individually.
struct Flat {
    shape: Shape,
    /// Impacts summed by the cubic map (reported, not differenced).
    summed: u64,
    values: Vec<f64>,
    error: f64,
}

fn flatten<const N: usize>(
    t0: f64,
    impacts: &[(f64, [f64; N], [f64; N])],
    outcome: &Outcome<N>,
) -> Option<Flat> {
    let (shape, t_start, t_end, y, summed, error) = match *outcome {
        Outcome::NotApplicable => return None,
        Outcome::Complete {
            t_start,
            t,
            y,
            impacts: n,
            error,
        } => (Shape::Complete(impacts.len()), t_start, t, y, n, error),
        Outcome::Incomplete {
            t_start,
            t,
            y,
            impacts: n,
            error,
        } => (Shape::Incomplete(impacts.len()), t_start, t, y, n, error),
    };
    let mut values = Vec::with_capacity(2 + N + impacts.len() * (1 + 2 * N));
    values.extend([t_start - t0, t_end - t0]);
    values.extend(y);
    for (t, before, after) in impacts {
        values.push(t - t0);
        values.extend(before);
        values.extend(after);
    }
    Some(Flat {
        shape,
        summed,
        values,
        error,
    })
}

/// A kept sequence with its derivatives.
struct Entry<const N: usize> {
    start: [f64; N],
    /// Half-width of the box probed in each component (zero: must match exactly).
    reach: [f64; N],
    /// `None`: the probes changed shape; always sum afresh here.
    model: Option<Linear<N>>,
}

struct Linear<const N: usize> {
    base: Flat,
    /// First derivatives of the flat values along each component (empty if not probed).
    d1: [Vec<f64>; N],
    /// Second difference of the end time along each component (absolute).
    curvature: [f64; N],
    /// Error of each first derivative of the end time, from the probes' error estimates.
    slope_error: [f64; N],
}

/// The kept sequences of one run.
#[derive(Default)]
pub struct Recurrence<const N: usize> {
    entries: Vec<Entry<N>>,
    recent: Vec<[f64; N]>,
    /// Sequences taken from a kept one instead of being summed.
    pub reused: u64,
    /// Sequences kept (each cost [`PROBES`] extra sums per probed component).
    pub kept: u64,
}

/// Extra sums per kept sequence and probed component (one on each side).
pub const PROBES: u64 = 2;

fn reach_of<const N: usize>(y: &[f64; N], pos: usize) -> [f64; N] {
    let mut r = [0.0; N];
    for i in 0..N {
        if i != pos {
            r[i] = REACH * (y[i].abs() + REACH);
        }
    }
    r
}

fn inside<const N: usize>(y: &[f64; N], start: &[f64; N], reach: &[f64; N]) -> bool {
    (0..N).all(|i| {
        if reach[i] == 0.0 {
            y[i] == start[i]
        } else {
            (y[i] - start[i]).abs() <= reach[i]
        }
    })
}

impl<const N: usize> Recurrence<N> {
    /// Sums the chatter sequence that starts with the post-impact state `y` at time `t`, as
    /// [`chatter::sum`] does, taking it from a kept sequence when one starts close enough.
    pub fn sum<M: ImpactingSystem<N>>(
        &mut self,
        m: &M,
        t: f64,
        y: &[f64; N],
        tol: f64,
        memory: &mut SeriesMemory,
        on_impact: &mut ImpactSink<'_, N>,
    ) -> Outcome<N> {
        let found = self
            .entries
            .iter()
            .position(|e| inside(y, &e.start, &e.reach));
        if let Some(k) = found {
            if let Some(out) = self.entries[k].reuse(t, y, tol, on_impact) {
                self.reused += 1;
                return out;
            }
            return chatter::sum(m, t, y, tol, memory, on_impact);
        }
        let mut impacts = Vec::new();
        let outcome = {
            let mut record = |ti: f64, before: &[f64; N], after: &[f64; N]| {
                impacts.push((ti, *before, *after));
                on_impact(ti, before, after);
            };
            chatter::sum(m, t, y, tol, memory, &mut record)
        };
        let Some(base) = flatten(t, &impacts, &outcome) else {
            return outcome;
        };
        let reach = reach_of(y, M::POS);
        // Keeping costs the probes: a motion that drifts (each start near the last but never
        // inside a kept box) must not pay that on every sequence, so a new sequence is kept
        // only when the reuses so far have paid for the ones kept before.
        let probed = reach.iter().filter(|&&r| r > 0.0).count() as u64;
        let paid = self.kept == 0 || self.kept * PROBES * probed <= self.reused;
        if paid && self.recent.iter().any(|r| inside(y, r, &reach)) {
            self.kept += 1;
            let model = Self::probe(m, t, y, &reach, tol, memory, base);
            self.recent.retain(|r| !inside(y, r, &reach));
            if self.entries.len() >= CAPACITY {
                self.entries.remove(0);
            }
            self.entries.push(Entry {
                start: *y,
                reach,
                model,
            });
        } else {
            if self.recent.len() >= CAPACITY {
                self.recent.remove(0);
            }
            self.recent.push(*y);
        }
        outcome
    }

    /// Central differences of the chatter map around `y` (`None` if a probe changes shape).
    fn probe<M: ImpactingSystem<N>>(
        m: &M,
        t: f64,
        y: &[f64; N],
        reach: &[f64; N],
        tol: f64,
        memory: &mut SeriesMemory,
        base: Flat,
    ) -> Option<Linear<N>> {
        let mut d1: [Vec<f64>; N] = std::array::from_fn(|_| Vec::new());
        let mut curvature = [0.0; N];
        let mut slope_error = [0.0; N];
        for i in 0..N {
            let h = reach[i];
            if h == 0.0 {
                continue;
            }
            let mut side = |sign: f64| {
                let mut z = *y;
                z[i] += sign * h;
                let mut impacts = Vec::new();
                let outcome = {
                    let mut record = |ti: f64, before: &[f64; N], after: &[f64; N]| {
                        impacts.push((ti, *before, *after));
                    };
                    chatter::sum(m, t, &z, tol, memory, &mut record)
                };
                flatten(t, &impacts, &outcome).filter(|f| f.shape == base.shape)
            };
            let plus = side(1.0)?;
            let minus = side(-1.0)?;
            d1[i] = plus
                .values
                .iter()
                .zip(&minus.values)
                .map(|(p, q)| (p - q) / (2.0 * h))
                .collect();
            curvature[i] =
                (plus.values[1] - 2.0 * base.values[1] + minus.values[1]).abs() / (h * h);
            slope_error[i] = (plus.error + minus.error) / (2.0 * h);
        }
        Some(Linear {
            base,
            d1,
            curvature,
            slope_error,
        })
    }
}

impl<const N: usize> Entry<N> {
    /// The kept sequence moved to the start `y` at time `t`, if its estimate is within `tol`.
    fn reuse(
        &self,
        t: f64,
        y: &[f64; N],
        tol: f64,
        on_impact: &mut ImpactSink<'_, N>,
    ) -> Option<Outcome<N>> {
        let lin = self.model.as_ref()?;
        let mut dy = [0.0; N];
        for i in 0..N {
            dy[i] = y[i] - self.start[i];
        }
        let (mut slope, mut quadratic) = (0.0, 0.0);
        for i in 0..N {
            slope += lin.slope_error[i] * dy[i].abs();
            quadratic += lin.curvature[i].sqrt() * dy[i].abs();
        }
        let error = lin.base.error + slope + 0.5 * quadratic * quadratic;
        if error.is_nan() || error > tol {
            return None;
        }
        let mut values = lin.base.values.clone();
        for i in 0..N {
            if dy[i] != 0.0 && !lin.d1[i].is_empty() {
                for (v, d) in values.iter_mut().zip(&lin.d1[i]) {
                    *v += d * dy[i];
                }
            }
        }
        let state = |at: usize| -> [f64; N] { std::array::from_fn(|j| values[at + j]) };
        let count = match lin.base.shape {
            Shape::Complete(n) | Shape::Incomplete(n) => n,
        };
        for k in 0..count {
            let at = 2 + N + k * (1 + 2 * N);
            on_impact(t + values[at], &state(at + 1), &state(at + 1 + N));
        }
        let (t_start, t_end, y_end) = (t + values[0], t + values[1], state(2));
        Some(match lin.base.shape {
            Shape::Complete(_) => Outcome::Complete {
                t_start,
                t: t_end,
                y: y_end,
                impacts: lin.base.summed,
                error,
            },
            Shape::Incomplete(_) => Outcome::Incomplete {
                t_start,
                t: t_end,
                y: y_end,
                impacts: lin.base.summed,
                error,
            },
        })
    }
}
