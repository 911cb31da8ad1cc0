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
/// Extra sums per kept sequence and probed component (one on each side).
pub const PROBES: u64 = 2;

/// A summed sequence laid out flat, times relative to its start: `[t_start, t_end, y_end…]`
/// then `[t, before…, after…]` for each impact solved individually. Two sequences have the
/// same shape when both are complete (or both not) and their layouts have the same length.
struct Flat {
    complete: bool,
    /// Impacts summed by the cubic map (reported, not differenced).
    summed: u64,
    values: Vec<f64>,
    error: f64,
}

impl Flat {
    fn same_shape(&self, other: &Flat) -> bool {
        self.complete == other.complete && self.values.len() == other.values.len()
    }
}

/// Length of the head of a flat layout, and of each impact's record in it.
const fn layout<const N: usize>() -> (usize, usize) {
    (2 + N, 1 + 2 * N)
}

/// [`chatter::sum`] at `y`, laid out flat (`None` when the map does not apply). Every impact
/// solved individually also goes to `forward`, if given.
fn sum_flat<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    t: f64,
    y: &[f64; N],
    tol: f64,
    memory: &mut SeriesMemory,
    mut forward: Option<&mut ImpactSink<'_, N>>,
) -> (Outcome<N>, Option<Flat>) {
    let (head, record) = layout::<N>();
    let mut values = vec![0.0; head];
    let outcome = {
        let mut keep = |ti: f64, before: &[f64; N], after: &[f64; N]| {
            values.push(ti - t);
            values.extend(before);
            values.extend(after);
            if let Some(f) = forward.as_mut() {
                f(ti, before, after);
            }
        };
        chatter::sum(m, t, y, tol, memory, &mut keep)
    };
    debug_assert_eq!((values.len() - head) % record, 0);
    let (complete, t_start, t_end, y_end, summed, error) = match outcome {
        Outcome::NotApplicable => return (outcome, None),
        Outcome::Complete {
            t_start,
            t,
            y,
            impacts,
            error,
        } => (true, t_start, t, y, impacts, error),
        Outcome::Incomplete {
            t_start,
            t,
            y,
            impacts,
            error,
        } => (false, t_start, t, y, impacts, error),
    };
    values[0] = t_start - t;
    values[1] = t_end - t;
    values[2..head].copy_from_slice(&y_end);
    let flat = Flat {
        complete,
        summed,
        values,
        error,
    };
    (outcome, Some(flat))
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

/// Pushes `item`, dropping the oldest beyond [`CAPACITY`].
fn push_bounded<T>(list: &mut Vec<T>, item: T) {
    if list.len() >= CAPACITY {
        list.remove(0);
    }
    list.push(item);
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
        if let Some(e) = self.entries.iter().find(|e| inside(y, &e.start, &e.reach)) {
            if let Some(out) = e.reuse(t, y, tol, on_impact) {
                self.reused += 1;
                return out;
            }
            return chatter::sum(m, t, y, tol, memory, on_impact);
        }
        let reach = reach_of(y, M::POS);
        // Keeping costs the probes: a motion that drifts (each start near the last but never
        // inside a kept box) must not pay that on every sequence, so a new sequence is kept
        // only when the reuses so far have paid for the ones kept before.
        let probed = reach.iter().filter(|&&r| r > 0.0).count() as u64;
        let paid = self.kept == 0 || self.kept * PROBES * probed <= self.reused;
        if !(paid && self.recent.iter().any(|r| inside(y, r, &reach))) {
            let outcome = chatter::sum(m, t, y, tol, memory, on_impact);
            if !matches!(outcome, Outcome::NotApplicable) {
                push_bounded(&mut self.recent, *y);
            }
            return outcome;
        }
        let (outcome, base) = sum_flat(m, t, y, tol, memory, Some(on_impact));
        if let Some(base) = base {
            self.kept += 1;
            let model = Self::probe(m, t, y, &reach, tol, memory, base);
            self.recent.retain(|r| !inside(y, r, &reach));
            let entry = Entry {
                start: *y,
                reach,
                model,
            };
            push_bounded(&mut self.entries, entry);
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
                sum_flat(m, t, &z, tol, memory, None)
                    .1
                    .filter(|f| f.same_shape(&base))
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
        let (head, record) = layout::<N>();
        for at in (head..values.len()).step_by(record) {
            on_impact(t + values[at], &state(at + 1), &state(at + 1 + N));
        }
        let (t_start, t_end, y_end) = (t + values[0], t + values[1], state(2));
        let (impacts, complete) = (lin.base.summed, lin.base.complete);
        Some(if complete {
            Outcome::Complete {
                t_start,
                t: t_end,
                y: y_end,
                impacts,
                error,
            }
        } else {
            Outcome::Incomplete {
                t_start,
                t: t_end,
                y: y_end,
                impacts,
                error,
            }
        })
    }
}
