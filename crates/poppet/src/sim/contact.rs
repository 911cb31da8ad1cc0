//! Locating contacts with the seat and extrema of the position inside one step, on the step's
//! interpolant (DOP853's dense output or a Taylor step's polynomial). A contact that dips
//! through the seat and back within a step is found by sampling the interpolant and locating
//! every interior minimum of the position.

use crate::flow::{Interpolant, Step};
use crate::model::Frame;

/// Number of sub-intervals sampled in a step that might touch the seat (before the halving
/// that the acceleration bound asks for).
pub const SAMPLES: usize = 8;

/// What the scan of one step found.
#[derive(Debug, Clone, Default)]
pub struct Scan {
    /// Normalised time of the first contact with the seat, if any.
    pub contact: Option<f64>,
    /// Normalised times of the position maxima before the contact (or in the whole step).
    pub maxima: Vec<f64>,
}

/// Whether an accepted step might touch a stop (the seat in [`Frame::SEAT`]), from its end
/// values alone.
///
/// With `a` a bound on the acceleration over the step (twice the larger end value plus their
/// difference), the position stays above the concave parabolas `g0 + v0 t - a t²/2` from the
/// start and `g1 - v1 s - a s²/2` from the end. Each is positive up to its first root; when
/// the two positive stretches cover the step, the step cannot reach the seat. Otherwise the
/// step is scanned on its dense output.
pub fn may_touch<const N: usize>(
    step: &Step<[f64; N]>,
    pos: usize,
    vel: usize,
    frame: Frame,
) -> bool {
    may_touch_within(step, pos, vel, frame, acceleration_estimate(step, vel))
}

/// The acceleration bound [`may_touch`] takes for a step from its ends alone: twice the larger
/// end value plus their difference.
pub fn acceleration_estimate<const N: usize>(step: &Step<[f64; N]>, vel: usize) -> f64 {
    let (a0, a1) = (step.f0[vel], step.f1[vel]);
    2.0 * a0.abs().max(a1.abs()) + (a1 - a0).abs()
}

/// [`may_touch`] with a given bound `a` on the acceleration over the step (a Taylor step
/// bounds its polynomial's second derivative from its coefficients).
pub fn may_touch_within<const N: usize>(
    step: &Step<[f64; N]>,
    pos: usize,
    vel: usize,
    frame: Frame,
    a: f64,
) -> bool {
    let (g0, g1) = (frame.gap(step.y0[pos]), frame.gap(step.y1[pos]));
    if g1 <= 0.0 || g0 <= 0.0 {
        return true;
    }
    let s = frame.sign;
    let (v0, v1) = (s * step.y0[vel], s * step.y1[vel]);
    reach(g0, v0, a) + reach(g1, -v1, a) < step.h
}

/// [`may_touch_within`] for a step that departs from the stop itself (after an impact or a
/// release): its start is on the stop, not a contact. Moving away with speed `v0 > 0`, the
/// gap stays above `v0 t - a t²/2`, open up to `2 v0 / a`; when that and the stretch from the
/// end cover the step, the step cannot come back to the stop (a departure at rest, `v0 = 0`,
/// is never cleared: it is scanned).
pub fn may_touch_departing<const N: usize>(
    step: &Step<[f64; N]>,
    pos: usize,
    vel: usize,
    frame: Frame,
    a: f64,
) -> bool {
    let g1 = frame.gap(step.y1[pos]);
    let s = frame.sign;
    let (v0, v1) = (s * step.y0[vel], s * step.y1[vel]);
    if g1 <= 0.0 || v0.is_nan() || v0 <= 0.0 {
        return true;
    }
    reach(0.0, v0, a) + reach(g1, -v1, a) < step.h
}

/// First positive root of `g + v t - a t² / 2` for a gap `g > 0` (infinite if it never
/// vanishes): how long the gap surely stays open under acceleration at most `a`.
fn reach(g: f64, v: f64, a: f64) -> f64 {
    if a > 0.0 {
        (v + (v * v + 2.0 * a * g).sqrt()) / a
    } else if v < 0.0 {
        g / -v
    } else {
        f64::INFINITY
    }
}

/// Root of `phi` in `[a, b]`, where `phi(a)` and `phi(b)` have opposite signs (or one is zero),
/// by Newton steps safeguarded with bisection; `phi` returns value and derivative.
pub fn bracketed_root(mut a: f64, mut b: f64, phi: impl Fn(f64) -> (f64, f64)) -> f64 {
    let (fa, _) = phi(a);
    let (fb, _) = phi(b);
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let a_positive = fa > 0.0;
    let mut x = if (fa - fb).abs() > 0.0 {
        (a - fa * (b - a) / (fb - fa)).clamp(a, b)
    } else {
        0.5 * (a + b)
    };
    for _ in 0..100 {
        let (fx, dfx) = phi(x);
        if fx == 0.0 {
            return x;
        }
        if (fx > 0.0) == a_positive {
            a = x;
        } else {
            b = x;
        }
        let newton = x - fx / dfx;
        let next = if newton.is_finite() && newton > a && newton < b {
            newton
        } else {
            0.5 * (a + b)
        };
        let width = (b - a).abs();
        if (next - x).abs() <= 2.0 * f64::EPSILON * x.abs().max(1e-300)
            || width <= 4.0 * f64::EPSILON
        {
            return next;
        }
        x = next;
    }
    x
}

/// The position maxima (above the seat) inside a step that cannot touch the seat, as
/// normalised times: where the velocity, sampled at `samples` sub-intervals, turns from
/// rising to falling, located by [`bracketed_root`]. The same maxima [`scan`] finds, at the
/// cost of the velocity alone (with no contact possible, the gap need not be sampled).
pub fn maxima<const N: usize, D: Interpolant<[f64; N]>>(
    dense: &D,
    vel: usize,
    frame: Frame,
    samples: usize,
) -> Vec<f64> {
    let s = frame.sign;
    let h = dense.h();
    let v = |th: f64| {
        let (val, der) = dense.component(vel, th);
        (s * val, s * der * h)
    };
    let mut out = Vec::new();
    let mut prev = (0.0, v(0.0).0);
    for j in 1..=samples {
        let th = j as f64 / samples as f64;
        let cur = (th, v(th).0);
        if prev.1 > 0.0 && cur.1 < 0.0 {
            out.push(bracketed_root(prev.0, cur.0, v));
        }
        prev = cur;
    }
    out
}

/// Scans one step for the first contact with a stop (the seat in [`Frame::SEAT`]) and the
/// maxima of the gap to it before the contact (for the seat: of the position).
///
/// `departing` marks a step that starts on the seat (after an impact or a release): its start
/// is not a contact. `want_maxima` asks for the maxima to be located. The step is sampled at
/// `samples` sub-intervals (the simulator takes [`SAMPLES`]). With `bound`, a bound on the
/// acceleration over the whole step (a Taylor step's from its coefficients, a DOP853 step's
/// estimated by [`acceleration_estimate`]), a sub-interval
/// between two samples above the seat is halved until the bound shows that the gap cannot
/// vanish inside it (as in [`may_touch_within`]), so that no dip through the seat between
/// samples is missed.
#[allow(clippy::too_many_arguments)]
pub fn scan<const N: usize, D: Interpolant<[f64; N]>>(
    dense: &D,
    pos: usize,
    vel: usize,
    frame: Frame,
    departing: bool,
    want_maxima: bool,
    samples: usize,
    bound: Option<f64>,
) -> Scan {
    // Values with their derivatives with respect to the normalised time of the step.
    let s = frame.sign;
    let h = dense.h();
    let g = |th: f64| {
        let (val, der) = dense.component(pos, th);
        (frame.gap(val), s * der * h)
    };
    let v = |th: f64| {
        let (val, der) = dense.component(vel, th);
        (s * val, s * der * h)
    };
    let mut out = Scan::default();
    let mut prev = (0.0, g(0.0).0, v(0.0).0);
    if departing {
        prev.1 = 0.0;
    }
    // The samples still to visit: the next of the `samples` evenly spaced ones, and above
    // them the points that halving inserts between the last visited one and the next (at
    // most one per halving level, so an inline stack holds them).
    let mut next = Pending::new(samples);
    // The bound in normalised time, and the narrowest sub-interval it is halved to: 2^-40
    // of the step (below a step's time resolution), so that a hop from the seat as short as
    // 2v/a (v the speed it leaves with) is still resolved. Only sub-intervals the bound
    // cannot clear are halved, so the depth is spent only next to the seat.
    let a_theta = bound.map(|a| a * h * h);
    let narrowest = (-40f64).exp2();
    let mut prev_slope = g(0.0).1;
    // A departure from a stop away from the origin (a lift stop at x = h) opens a gap that
    // stays below the resolution of the position there (a few ulps of h, the interpolant's
    // rounding) for a while and reads as zero or as a rounding either side of it. While it
    // moves away from the stop at every sample since the start, that gap is open all the
    // same (2026-12-17: read as a contact, the departure grazed the stop again and again at
    // the same time).
    let resolution = 4.0 * f64::EPSILON * frame.bound.abs();
    let mut unresolved = departing;
    while let Some(th) = next.pop() {
        let (gap, slope) = g(th);
        let mut cur = (th, gap, v(th).0);
        if unresolved {
            if gap.abs() <= resolution && prev.2 >= 0.0 && cur.2 > 0.0 {
                cur.1 = f64::MIN_POSITIVE;
            } else {
                unresolved = false;
            }
        }
        if let Some(a) = a_theta {
            let width = th - prev.0;
            // A sub-interval from the seat itself counts when the gap opens there (a
            // departure upwards): it may close again before the next sample.
            let open = prev.1 > 0.0 || (prev.1 == 0.0 && prev_slope > 0.0);
            if open
                && cur.1 > 0.0
                && width > narrowest
                && reach(prev.1, prev_slope, a) + reach(cur.1, -slope, a) < width
                && next.halve(th, prev.0 + 0.5 * width)
            {
                continue;
            }
        }
        // Departing upwards and found below the seat again while rising: the hop's top and
        // its fall lie in between. Look closer until a sample brackets them; a hop shorter
        // than the narrowest sub-interval is a contact at the start.
        if prev.1 == 0.0 && prev.2 > 0.0 && cur.1 <= 0.0 && cur.2 > 0.0 {
            let width = th - prev.0;
            if width > narrowest && next.halve(th, prev.0 + 0.5 * width) {
                continue;
            }
            out.contact = Some(prev.0);
            return out;
        }
        prev_slope = slope;
        // An interior extremum of the position between the samples.
        let turning = |lo: f64, hi: f64| bracketed_root(lo, hi, v);
        if prev.2 > 0.0 && cur.2 < 0.0 {
            let tm = turning(prev.0, cur.0);
            let gm = g(tm).0;
            if gm > 0.0 {
                if want_maxima {
                    out.maxima.push(tm);
                }
                if cur.1 <= 0.0 {
                    out.contact = Some(bracketed_root(tm, cur.0, g));
                    return out;
                }
            } else if prev.1 <= 0.0 {
                // Left the seat and came back without rising above it: a contact at the start.
                out.contact = Some(prev.0);
                return out;
            }
        }
        if cur.1 <= 0.0 {
            if prev.1 > 0.0 {
                out.contact = Some(bracketed_root(prev.0, cur.0, g));
                return out;
            }
            if prev.2 <= 0.0 {
                // Departing with no upward motion: the contact is at the start.
                out.contact = Some(prev.0);
                return out;
            }
        } else if prev.2 < 0.0 && cur.2 > 0.0 {
            let tm = turning(prev.0, cur.0);
            if g(tm).0 <= 0.0 && prev.1 > 0.0 {
                out.contact = Some(bracketed_root(prev.0, tm, g));
                return out;
            }
        }
        prev = cur;
    }
    out
}

/// The points [`scan`] has still to visit, nearest first: the evenly spaced samples, and the
/// midpoints halving puts in front of them. Halving stops at 2^-40 of the step, so the inline
/// stack (depth [`Pending::DEPTH`]) always has room; were it full, the sub-interval is taken
/// as it is (as at the narrowest width).
struct Pending {
    samples: usize,
    /// The next evenly spaced sample (1-based).
    j: usize,
    inserted: [f64; Pending::DEPTH],
    len: usize,
}

impl Pending {
    const DEPTH: usize = 96;

    fn new(samples: usize) -> Self {
        Pending {
            samples,
            j: 1,
            inserted: [0.0; Pending::DEPTH],
            len: 0,
        }
    }

    fn pop(&mut self) -> Option<f64> {
        if self.len > 0 {
            self.len -= 1;
            return Some(self.inserted[self.len]);
        }
        if self.j > self.samples {
            return None;
        }
        let th = self.j as f64 / self.samples as f64;
        self.j += 1;
        Some(th)
    }

    /// Puts `th` back and `mid` in front of it; false (nothing changed) when full.
    fn halve(&mut self, th: f64, mid: f64) -> bool {
        if self.len + 2 > Self::DEPTH {
            return false;
        }
        self.inserted[self.len] = th;
        self.inserted[self.len + 1] = mid;
        self.len += 2;
        true
    }
}
