//! The motion inside a summed chatter sequence, laid out for samples: its flights one by one
//! (those solved from the series, those the cubic map took, and the geometric tail's, taken
//! again by the cubic map) down to bounces lower than a stated fraction of the first, then
//! the rest of the sequence on the seat.

use super::chatter::{self, Outcome};
use crate::model::ImpactingSystem;
use serde::{Deserialize, Serialize};

/// How samples show a summed chatter sequence.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "form", rename_all = "kebab-case")]
pub enum ChatterSamples {
    /// The bounces as they happen: each flight integrated from the state after its impact,
    /// down to flights whose height is below `min_lift` times the first flight's; the rest of
    /// the sequence on the seat, the other components moving linearly to the accumulation
    /// state over it.
    Motion {
        /// Lowest bounce drawn, relative to the sequence's first.
        min_lift: f64,
    },
    /// The compact form: the whole sequence drawn on the seat, the other components moving
    /// linearly from its first impact to its end.
    Seat,
}

impl ChatterSamples {
    /// The lowest bounce sampled unless told otherwise: a billionth of the first.
    pub const DEFAULT_MIN_LIFT: f64 = 1e-9;
    /// Bounces sampled down to [`Self::DEFAULT_MIN_LIFT`] unless told otherwise.
    pub const DEFAULT: ChatterSamples = ChatterSamples::Motion {
        min_lift: Self::DEFAULT_MIN_LIFT,
    };
}

impl Default for ChatterSamples {
    fn default() -> Self {
        ChatterSamples::DEFAULT
    }
}

/// A stretch of a summed sequence (states in the seat's frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece<const N: usize> {
    /// A flight from the state `z0` just after an impact at `t0`, landing at `t1`.
    Flight {
        /// Start.
        t0: f64,
        /// State after the impact law at `t0`.
        z0: [f64; N],
        /// Time of the next impact.
        t1: f64,
    },
    /// On the seat from `(t0, z0)` to `(t1, z1)`.
    Seat {
        /// Start.
        t0: f64,
        /// State there.
        z0: [f64; N],
        /// End.
        t1: f64,
        /// State there.
        z1: [f64; N],
    },
}

impl<const N: usize> Piece<N> {
    /// Where the piece starts.
    pub fn t0(&self) -> f64 {
        match *self {
            Piece::Flight { t0, .. } | Piece::Seat { t0, .. } => t0,
        }
    }

    /// Where the piece ends.
    pub fn t1(&self) -> f64 {
        match *self {
            Piece::Flight { t1, .. } | Piece::Seat { t1, .. } => t1,
        }
    }
}

/// Most flights of a sequence's tail laid out (a bound for lifts close to zero).
const MAX_FLIGHTS: usize = 100_000;

/// The height of the flight from `z` (on the seat, moving up) under its acceleration there.
fn lift<M: ImpactingSystem<N>, const N: usize>(m: &M, z: &[f64; N]) -> f64 {
    let (v, a) = (z[M::VEL], m.rhs(z)[M::VEL]);
    if v > 0.0 && a < 0.0 {
        v * v / (2.0 * -a)
    } else {
        0.0
    }
}

/// On the seat, at rest.
fn seated<M: ImpactingSystem<N>, const N: usize>(z: &[f64; N]) -> [f64; N] {
    let mut z = *z;
    z[M::POS] = 0.0;
    z[M::VEL] = 0.0;
    z
}

/// The pieces of the sequence that starts with the post-impact state `after` at `t`, whose
/// impacts solved individually are `resolved` (time, state before, state after) and whose
/// summing ended in `outcome`. The flights the cubic map took are taken again from where it
/// started; for a complete sequence the tail's flights too, until they are below `samples`'
/// lift or the accumulation time, and the rest lies on the seat.
pub fn pieces<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    t: f64,
    after: &[f64; N],
    resolved: &[(f64, [f64; N], [f64; N])],
    outcome: &Outcome<N>,
    samples: ChatterSamples,
) -> Vec<Piece<N>> {
    let end = match *outcome {
        Outcome::Complete { t, y, .. } | Outcome::Incomplete { t, y, .. } => Some((t, y)),
        Outcome::NotApplicable => None,
    };
    let min_lift = match samples {
        ChatterSamples::Motion { min_lift } => min_lift,
        ChatterSamples::Seat => {
            return match end {
                Some((t1, y1)) => vec![Piece::Seat {
                    t0: t,
                    z0: seated::<M, N>(after),
                    t1,
                    z1: seated::<M, N>(&y1),
                }],
                None => Vec::new(),
            };
        }
    };
    let floor = min_lift * lift(m, after);
    let mut out = Vec::new();
    let (mut tk, mut z) = (t, *after);
    for &(ti, _, a) in resolved {
        out.push(Piece::Flight {
            t0: tk,
            z0: z,
            t1: ti,
        });
        tk = ti;
        z = a;
    }
    match *outcome {
        Outcome::NotApplicable => {}
        Outcome::Incomplete {
            t: tb, impacts, y, ..
        } => {
            // Exactly the flights the map took, the last landing where it handed back.
            for k in 0..impacts {
                let Some((tau, y_pre)) = chatter::cubic_flight(m, &z) else {
                    break;
                };
                let t1 = if k + 1 == impacts { tb } else { tk + tau };
                out.push(Piece::Flight { t0: tk, z0: z, t1 });
                tk = t1;
                z = m.impact(&y_pre);
            }
            if tk < tb {
                out.push(Piece::Seat {
                    t0: tk,
                    z0: seated::<M, N>(&z),
                    t1: tb,
                    z1: seated::<M, N>(&y),
                });
            }
        }
        Outcome::Complete { t: ta, y, .. } => {
            let mut taken = 0;
            while z[M::VEL] > 0.0 && lift(m, &z) >= floor && taken < MAX_FLIGHTS {
                taken += 1;
                let Some((tau, y_pre)) = chatter::cubic_flight(m, &z) else {
                    break;
                };
                if tk + tau > ta {
                    break;
                }
                out.push(Piece::Flight {
                    t0: tk,
                    z0: z,
                    t1: tk + tau,
                });
                tk += tau;
                z = m.impact(&y_pre);
            }
            out.push(Piece::Seat {
                t0: tk,
                z0: seated::<M, N>(&z),
                t1: ta,
                z1: seated::<M, N>(&y),
            });
        }
    }
    out
}
