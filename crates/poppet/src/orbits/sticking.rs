//! Orbits with complete chatter and sticking, followed in a parameter. Every such orbit leaves
//! the seat from the release point, so its section map is constant (multipliers 0) and the
//! orbit at each parameter value is the cycle from one release to the next. The branch ends
//! where sticking ends; there the chatter accumulates exactly at release, and that point is
//! located by bisection on the parameter.

use crate::cont::Special;
use crate::model::ImpactingSystem;
use crate::sim::{Event, Observer, SimOptions, Simulator};
use crate::Error;
use serde::Serialize;

/// One orbit with sticking.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StickingOrbit {
    /// The parameter value.
    pub param: f64,
    /// Release-to-release period.
    pub period: f64,
    /// Impacts per period, resolved and summed.
    pub impacts: u64,
    /// Time stuck on the seat per period.
    pub stuck_time: f64,
    /// Largest position in the cycle.
    pub max_position: f64,
    /// Label (`sticking-onset` at the located end, `boundary` at the range end).
    pub label: Option<Special>,
}

struct Cycle {
    impacts: u64,
    stick: Option<f64>,
    release: Option<f64>,
    max_pos: f64,
    pos: usize,
}

impl<const N: usize> Observer<N> for Cycle {
    fn event(&mut self, e: &Event<N>) {
        if self.release.is_some() {
            return;
        }
        match e {
            Event::Impact { .. } => self.impacts += 1,
            Event::Chatter { impacts, .. } => self.impacts += impacts,
            Event::Stick { t, .. } => self.stick = Some(*t),
            Event::Release { t, .. } if self.stick.is_some() => self.release = Some(*t),
            Event::Maximum { y, .. } => self.max_pos = self.max_pos.max(y[self.pos]),
            _ => {}
        }
    }
}

/// The cycle of `model` from the release state `release` to the next release, if it sticks
/// within `t_max`.
pub fn cycle<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    release: [f64; N],
    opts: &SimOptions,
    t_max: f64,
) -> Result<Option<StickingOrbit>, Error> {
    let mut o = *opts;
    o.maxima = true;
    let sim = Simulator::new(model, o)?;
    let mut c = Cycle {
        impacts: 0,
        stick: None,
        release: None,
        max_pos: 0.0,
        pos: M::POS,
    };
    sim.run(0.0, release, t_max, &mut c)?;
    Ok(match (c.stick, c.release) {
        (Some(ts), Some(tr)) => Some(StickingOrbit {
            param: f64::NAN,
            period: tr,
            impacts: c.impacts,
            stuck_time: tr - ts,
            max_position: c.max_pos,
            label: None,
        }),
        _ => None,
    })
}

/// Follows the orbit with sticking of `model` in `param` from its current value to `to` in
/// `n` steps; `release` gives the release state for a model. Ends at `to` or where sticking
/// ends (located to `1e-10` relative). A cycle counts as sticking if it sticks within 20
/// periods of the first one (and `t_max`). The structure of the cycle (how many excursions
/// between stays on the seat) may change along the way; the period then jumps.
pub fn continue_sticking<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    param: &str,
    to: f64,
    n: usize,
    release: &dyn Fn(&M) -> [f64; N],
    opts: &SimOptions,
    t_max: f64,
) -> Result<Vec<StickingOrbit>, Error> {
    let from = model.param(param)?;
    if n == 0 || !to.is_finite() {
        return Err(Error::setting(
            "n",
            n as f64,
            "need n >= 1 steps and a finite end",
        ));
    }
    let horizon = std::cell::Cell::new(t_max);
    let at = |lam: f64| -> Result<Option<StickingOrbit>, Error> {
        let m = model.with_param(param, lam)?;
        Ok(cycle(&m, release(&m), opts, horizon.get())?.map(|mut o| {
            o.param = lam;
            o
        }))
    };
    let first =
        at(from)?.ok_or_else(|| Error::NoSolution(format!("no sticking at {param} = {from}")))?;
    // A cycle that has not stuck within 20 periods of the first does not stick.
    horizon.set(t_max.min(20.0 * first.period));
    let mut out = vec![first];
    for i in 1..=n {
        let lam = from + (to - from) * i as f64 / n as f64;
        match at(lam)? {
            Some(o) => out.push(o),
            None => {
                // Sticking ends between the last two values: bisect.
                let (mut a, mut b) = (out.last().map(|o| o.param).unwrap_or(from), lam);
                let mut last = out.last().cloned();
                for _ in 0..80 {
                    let mid = 0.5 * (a + b);
                    match at(mid)? {
                        Some(o) => {
                            a = mid;
                            last = Some(o);
                        }
                        None => b = mid,
                    }
                    if (b - a).abs() <= 1e-10 * (1.0 + a.abs()) {
                        break;
                    }
                }
                if let Some(mut o) = last {
                    o.label = Some(Special::StickingOnset);
                    out.push(o);
                }
                return Ok(out);
            }
        }
    }
    if let Some(o) = out.last_mut() {
        o.label = Some(Special::Boundary);
    }
    Ok(out)
}

/// The sticking-onset curve in two parameters: for each value of `p2` in `p2_values`, the
/// value of `p1` where sticking ends, located by [`continue_sticking`] from the first of
/// `p1_starts(v2)` at which the orbit sticks, up to `p1_to(v2)` (the model's own scales of
/// `p1` at that `p2` come from the caller). This is a curve of located points, not a continuation: past its border the
/// accumulation point of the chatter no longer exists, so the border is not a regular zero of
/// a smooth condition that an extended system could follow. Values of `p2` where no start
/// sticks are left out.
#[allow(clippy::too_many_arguments)]
pub fn sticking_onset_curve<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    p1: &str,
    p2: &str,
    p2_values: &[f64],
    p1_starts: &dyn Fn(f64) -> Vec<f64>,
    p1_to: &dyn Fn(f64) -> f64,
    release: &dyn Fn(&M) -> [f64; N],
    opts: &SimOptions,
) -> Result<Vec<(f64, f64)>, Error> {
    model.param(p1)?;
    let mut out = Vec::new();
    for &v2 in p2_values {
        let m2 = model.with_param(p2, v2)?;
        for s in p1_starts(v2) {
            let m = m2.with_param(p1, s)?;
            let Ok(b) = continue_sticking(&m, p1, p1_to(v2), 40, release, opts, 1e4) else {
                continue;
            };
            if let Some(p) = b.iter().find(|o| o.label == Some(Special::StickingOnset)) {
                out.push((p.param, v2));
                break;
            }
        }
    }
    Ok(out)
}
