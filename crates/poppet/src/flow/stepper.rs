//! The DOP853 stepper: one adaptive step at a time, with Hairer's error norm and PI step-size
//! control, rejection of trial stages outside the model's domain, and dense output on demand.

use super::dense::Dense;
use super::field::Field;
use super::stages::{dense_coefficient, dense_stages, error_components, step_stages};
use super::tableau::{STAGES, STAGES_DENSE};
use super::vector::Vector;
use crate::Error;
use serde::{Deserialize, Serialize};

/// Tolerances and step limits of the stepper.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepperOptions {
    /// Relative tolerance, in (0, 1).
    pub rtol: f64,
    /// Absolute tolerance, in (0, 1).
    pub atol: f64,
    /// Largest step allowed (infinite by default; `null` in JSON, absent in TOML, and read
    /// back as infinite).
    #[serde(with = "unbounded", default = "unbounded::none")]
    pub max_step: f64,
    /// Smallest step allowed before the run fails with a step-size underflow.
    pub min_step: f64,
}

/// An upper bound that may be infinite: JSON has no infinity, so it is written as `null` (as
/// serde_json writes any non-finite number; TOML leaves it out) and `null` or an absent value
/// reads back as no bound.
mod unbounded {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_some(v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }

    /// No bound: what an absent value reads as (TOML writes none for `None`).
    pub fn none() -> f64 {
        f64::INFINITY
    }
}

impl Default for StepperOptions {
    fn default() -> Self {
        StepperOptions {
            rtol: 1e-10,
            atol: 1e-10,
            max_step: f64::INFINITY,
            min_step: 1e-15,
        }
    }
}

impl StepperOptions {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), Error> {
        for (name, v) in [("rtol", self.rtol), ("atol", self.atol)] {
            if !(v > 0.0 && v < 1.0) {
                return Err(Error::setting(name, v, "tolerance must lie in (0, 1)"));
            }
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err(Error::setting("max_step", self.max_step, "must be > 0"));
        }
        if !(self.min_step.is_finite() && self.min_step > 0.0 && self.min_step < self.max_step) {
            return Err(Error::setting(
                "min_step",
                self.min_step,
                "must be finite, > 0 and below max_step",
            ));
        }
        Ok(())
    }
}

/// One accepted step.
#[derive(Debug, Clone, Copy)]
pub struct Step<V: Vector> {
    /// Start time.
    pub t0: f64,
    /// Step length.
    pub h: f64,
    /// State at the start.
    pub y0: V,
    /// Vector field at the start.
    pub f0: V,
    /// State at the end.
    pub y1: V,
    /// Vector field at the end.
    pub f1: V,
    /// Suggested length of the next step.
    pub h_next: f64,
}

impl<V: Vector> Step<V> {
    /// End time of the step.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }
}

/// The stepper with its stage workspace and counters.
#[derive(Debug, Clone)]
pub struct Dop853<V: Vector> {
    /// Tolerances and limits.
    pub opts: StepperOptions,
    k: [V; STAGES_DENSE],
    /// Vector-field evaluations so far.
    pub nfev: u64,
    /// Accepted steps so far.
    pub accepted: u64,
    /// Rejected trial steps so far (error too large or a stage outside the domain).
    pub rejected: u64,
    /// `SAFETY err_old^BETA` from the last accepted step (for the PI controller).
    old_factor: f64,
}

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.333;
const FAC_MAX: f64 = 6.0;
/// Weight of the previous error in the PI step-size controller (Hairer's `beta`; 0.04 cut the
/// rejected steps of the valve's impacting orbit from 28% to 8% and the evaluations by 12%).
const BETA: f64 = 0.04;

impl<V: Vector> Dop853<V> {
    /// A stepper with the given options (validate them first with [`StepperOptions::validate`]).
    pub fn new(opts: StepperOptions) -> Self {
        Dop853 {
            opts,
            k: [V::zero(); STAGES_DENSE],
            nfev: 0,
            accepted: 0,
            rejected: 0,
            old_factor: SAFETY * 0.6918309709189365, // 1e-4^BETA
        }
    }

    /// A starting step length for `y' = f(y)` at `y` (Hairer's heuristic for order 8).
    pub fn initial_step<F: Field<V>>(&mut self, f: &F, y: &V, fy: &V) -> f64 {
        let n = V::CONTROLLED;
        let (mut d0, mut d1) = (0.0, 0.0);
        for i in 0..n {
            let sk = self.opts.atol + self.opts.rtol * y.get(i).abs();
            d0 += (y.get(i) / sk).powi(2);
            d1 += (fy.get(i) / sk).powi(2);
        }
        let (d0, d1) = ((d0 / n as f64).sqrt(), (d1 / n as f64).sqrt());
        let mut h0 = if d0 < 1e-10 || d1 < 1e-10 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(self.opts.max_step);
        let mut y1 = *y;
        y1.axpy(h0, fy);
        self.nfev += 1;
        let Some(f1) = f.eval(&y1) else {
            return (h0 * 1e-3).max(self.opts.min_step * 10.0);
        };
        let mut d2 = 0.0;
        for i in 0..n {
            let sk = self.opts.atol + self.opts.rtol * y.get(i).abs();
            d2 += ((f1.get(i) - fy.get(i)) / sk).powi(2);
        }
        let d2 = (d2 / n as f64).sqrt() / h0;
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / 8.0)
        };
        (100.0 * h0).min(h1).min(self.opts.max_step)
    }

    /// One trial step of length `h` from `y` (with `fy = f(y)`): the new state, the vector field
    /// there and the scaled error norm. `None` when a stage leaves the model's domain.
    pub fn attempt<F: Field<V>>(&mut self, f: &F, y: &V, fy: &V, h: f64) -> Option<(V, V, f64)> {
        self.k[0] = *fy;
        self.nfev += STAGES as u64;
        let y1 = step_stages(f, y, h, &mut self.k)?;
        let f1 = f.eval(&y1)?;
        if !y1.all_finite() || !f1.all_finite() {
            return None;
        }
        self.k[STAGES] = f1;
        let (mut err5, mut err3) = (0.0, 0.0);
        for i in 0..V::CONTROLLED {
            let sk = self.opts.atol + self.opts.rtol * y.get(i).abs().max(y1.get(i).abs());
            let (e5, e3) = error_components(&self.k, i);
            err5 += (e5 / sk).powi(2);
            err3 += (e3 / sk).powi(2);
        }
        let err = if err5 == 0.0 && err3 == 0.0 {
            0.0
        } else {
            h.abs() * err5 / ((err5 + 0.01 * err3) * V::CONTROLLED as f64).sqrt()
        };
        Some((y1, f1, err))
    }

    /// Advances from `(t, y)` by one accepted step of at most `h_try` (and not past `t_max`),
    /// adapting the step to the tolerances. Trial stages outside the domain reject the step.
    pub fn advance<F: Field<V>>(
        &mut self,
        f: &F,
        t: f64,
        y: &V,
        fy: &V,
        h_try: f64,
        t_max: f64,
    ) -> Result<Step<V>, Error> {
        let mut h = h_try.min(self.opts.max_step);
        let mut was_rejected = false;
        loop {
            let mut last = false;
            if t + h >= t_max {
                h = t_max - t;
                last = true;
            }
            if h < self.opts.min_step && !last {
                return Err(Error::StepSizeUnderflow { t, h });
            }
            match self.attempt(f, y, fy, h) {
                Some((y1, f1, err)) if err <= 1.0 => {
                    self.accepted += 1;
                    // PI control: the step grows by SAFETY err_old^beta / err^(1/8 - 0.2 beta),
                    // within [FAC_MIN, FAC_MAX]. The factor of the previous error was computed
                    // at the previous step, so one power and no division lie between this
                    // step's error and the next step's length.
                    let mut growth =
                        (self.old_factor * err.powf(-(0.125 - 0.2 * BETA))).clamp(FAC_MIN, FAC_MAX);
                    self.old_factor = SAFETY * err.max(1e-4).powf(BETA);
                    if was_rejected {
                        growth = growth.min(1.0);
                    }
                    let h_next = (h * growth).min(self.opts.max_step);
                    return Ok(Step {
                        t0: t,
                        h,
                        y0: *y,
                        f0: *fy,
                        y1,
                        f1,
                        h_next,
                    });
                }
                Some((_, _, err)) => {
                    self.rejected += 1;
                    let fac = (err.sqrt().sqrt().sqrt() / SAFETY).min(1.0 / FAC_MIN);
                    h /= fac;
                    was_rejected = true;
                }
                None => {
                    self.rejected += 1;
                    h *= 0.25;
                    was_rejected = true;
                }
            }
            if h < self.opts.min_step {
                return Err(Error::StepSizeUnderflow { t, h });
            }
        }
    }

    /// The dense output of the step most recently accepted by [`advance`](Self::advance)
    /// (call it before the next step). `None` if an extra stage leaves the domain.
    pub fn dense<F: Field<V>>(&mut self, f: &F, step: &Step<V>) -> Option<Dense<V>> {
        let h = step.h;
        self.nfev += (STAGES_DENSE - STAGES - 1) as u64;
        dense_stages(f, &step.y0, h, &mut self.k)?;
        let mut dy = step.y1;
        dy.axpy(-1.0, &step.y0);
        let mut f1 = V::zero();
        f1.axpy(h, &self.k[0]);
        f1.axpy(-1.0, &dy);
        let mut f2 = dy;
        f2.axpy(1.0, &dy);
        f2.axpy(-h, &step.f1);
        f2.axpy(-h, &self.k[0]);
        let mut coef = [dy, f1, f2, V::zero(), V::zero(), V::zero(), V::zero()];
        for r in 0..4 {
            coef[3 + r].axpy(h, &dense_coefficient(&self.k, r));
        }
        Some(Dense {
            t0: step.t0,
            h,
            y0: step.y0,
            f: coef,
        })
    }
}

/// Integrates a smooth `y' = f(y)` from `(t0, y0)` to `t1 > t0` with adaptive steps. Returns
/// the final value and the stepper (for its counters).
pub fn integrate<V: Vector, F: Field<V>>(
    f: &F,
    t0: f64,
    y0: V,
    t1: f64,
    opts: StepperOptions,
) -> Result<(V, Dop853<V>), Error> {
    opts.validate()?;
    if !(t1.is_finite() && t0.is_finite() && t1 > t0) {
        return Err(Error::setting("t1", t1, "must be finite and after t0"));
    }
    let mut st = Dop853::new(opts);
    st.nfev += 1;
    let mut fy = f
        .eval(&y0)
        .ok_or_else(|| Error::InvalidState("outside the model's domain".into()))?;
    let mut h = st.initial_step(f, &y0, &fy);
    let (mut t, mut y) = (t0, y0);
    while t < t1 {
        let step = st.advance(f, t, &y, &fy, h, t1)?;
        t = step.t1();
        if step.h == t1 - step.t0 {
            t = t1;
        }
        y = step.y1;
        fy = step.f1;
        h = step.h_next;
    }
    Ok((y, st))
}
