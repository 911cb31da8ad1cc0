//! Settings of a hybrid run. Every tolerance has a name, a default and a place in the
//! results' metadata.

use super::sequence::ChatterSamples;
use crate::flow::{Method, StepperOptions};
use crate::Error;
use serde::{Deserialize, Serialize};

/// How chatter (an accumulation of impacts) is treated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "kebab-case")]
pub enum ChatterMode {
    /// Sum the sequence with the local chatter map once its estimated error in the
    /// accumulation time is below `tol`.
    Sum {
        /// Error bound on the accumulation time.
        tol: f64,
    },
    /// Resolve every impact with the integrator until the impact velocity falls below the
    /// velocity floor (for checking the chatter map).
    Resolve,
}

/// Which trajectory samples are sent to the observer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sampling {
    /// No samples.
    None,
    /// Every accepted step end and both sides of every event.
    Steps,
    /// Uniformly spaced times `t0, t0 + dt, ...` from the dense output.
    Every(f64),
    /// Every accepted step end and both sides of every event, as [`Sampling::Steps`], and
    /// `n - 1` points inside each step from its dense output (inside summed chatter, `n`
    /// points along each flight): smooth curves for figures.
    Dense(u32),
}

/// Settings of a hybrid run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimOptions {
    /// Stepper tolerances and limits.
    pub stepper: StepperOptions,
    /// Chatter treatment.
    pub chatter: ChatterMode,
    /// Impacts slower than this on a seat that holds start sticking (the rest of the sequence
    /// is not resolved; its duration is reported as the error of the sticking time).
    pub velocity_floor: f64,
    /// Contacts slower than this where the seat force pushes off are grazing contacts.
    pub graze_velocity: f64,
    /// Locate and report maxima of the position (section crossings).
    pub maxima: bool,
    /// Samples sent to the observer.
    pub sampling: Sampling,
    /// Stop with an error after this many accepted steps.
    pub max_steps: u64,
    /// Stop with an error after this many events.
    pub max_events: u64,
    /// Stop early ([`Stop::Settled`](super::Stop::Settled)) once the flight has settled on an
    /// equilibrium: `|f(y)| <= settle_tol (1 + |y|)` (max norms) at a step end. Held on a stop
    /// other than the seat, the same test on the held field settles a run on a
    /// pseudo-equilibrium; held on the seat, a run is never settled (it goes on to its end or
    /// a release). `None` never stops early. Near a stable equilibrium explicit steps are
    /// stability-limited, so this saves sweeps most of their time there.
    pub settle_tol: Option<f64>,
    /// Take a chatter sequence that starts close to one already summed in this run from that
    /// one's result and derivatives (see [`recurrence`](super::recurrence)), with the
    /// linearisation's error in the estimate. On a periodic motion with chatter this saves
    /// most of the summing; `false` sums every sequence afresh. Absent from older option
    /// files, it reads as `true`.
    #[serde(default = "reuse_by_default")]
    pub reuse_chatter: bool,
    /// Which stepper takes the free flights ([`Method::Auto`]: Taylor steps for models with
    /// series, DOP853 for the others). Absent from older option files, it reads as `Auto`.
    #[serde(default)]
    pub flights: Method,
    /// How samples show summed chatter ([`ChatterSamples::DEFAULT`]: the bounces down to a
    /// billionth of the first). Absent from older option files, it reads as the default.
    #[serde(default)]
    pub chatter_samples: ChatterSamples,
}

fn reuse_by_default() -> bool {
    true
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            stepper: StepperOptions::default(),
            chatter: ChatterMode::Sum {
                tol: SimOptions::DEFAULT_CHATTER_TOL,
            },
            velocity_floor: 1e-9,
            graze_velocity: 1e-9,
            maxima: true,
            sampling: Sampling::None,
            max_steps: SimOptions::DEFAULT_MAX_STEPS,
            max_events: SimOptions::DEFAULT_MAX_EVENTS,
            settle_tol: None,
            reuse_chatter: true,
            flights: Method::Auto,
            chatter_samples: ChatterSamples::DEFAULT,
        }
    }
}

impl Sampling {
    /// Points per step of a [`Sampling::Dense`] trajectory unless told otherwise (the step
    /// end and three inside it: smooth curves at the zoom of a figure of a few periods).
    pub const DEFAULT_POINTS_PER_STEP: u32 = 4;
}

impl SimOptions {
    /// The step budget of a run unless told otherwise: ten million steps, spent in flight and
    /// in sticking alike (a run that keeps every step writes about 80 bytes a step).
    pub const DEFAULT_MAX_STEPS: u64 = 10_000_000;

    /// The error bound on chatter accumulation times unless told otherwise.
    pub const DEFAULT_CHATTER_TOL: f64 = 1e-11;

    /// The event budget of a run unless told otherwise.
    pub const DEFAULT_MAX_EVENTS: u64 = 100_000_000;

    /// The default options with the stepper's relative and absolute tolerances both `tol`.
    pub fn at_tolerance(tol: f64) -> Self {
        let mut o = SimOptions::default();
        o.stepper.rtol = tol;
        o.stepper.atol = tol;
        o
    }

    /// Checks every setting.
    pub fn validate(&self) -> Result<(), Error> {
        self.stepper.validate()?;
        if let ChatterMode::Sum { tol } = self.chatter {
            if !(tol > 0.0 && tol < 1.0) {
                return Err(Error::setting("chatter_tol", tol, "must lie in (0, 1)"));
            }
        }
        for (name, v) in [
            ("velocity_floor", self.velocity_floor),
            ("graze_velocity", self.graze_velocity),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::setting(name, v, "must be finite and >= 0"));
            }
        }
        if let Sampling::Every(dt) = self.sampling {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(Error::setting(
                    "dt",
                    dt,
                    "sample spacing must be finite and > 0",
                ));
            }
        }
        if let Sampling::Dense(n) = self.sampling {
            if !(1..=1000).contains(&n) {
                return Err(Error::setting(
                    "points_per_step",
                    n as f64,
                    "must lie in 1..=1000",
                ));
            }
        }
        if let ChatterSamples::Motion { min_lift } = self.chatter_samples {
            if !(min_lift > 0.0 && min_lift < 1.0) {
                return Err(Error::setting(
                    "min_lift",
                    min_lift,
                    "lowest bounce sampled must lie in (0, 1)",
                ));
            }
        }
        if let Some(t) = self.settle_tol {
            if !(t.is_finite() && t > 0.0) {
                return Err(Error::setting("settle_tol", t, "must be finite and > 0"));
            }
        }
        if self.max_steps == 0 || self.max_events == 0 {
            return Err(Error::setting("max_steps", 0.0, "budgets must be positive"));
        }
        Ok(())
    }
}
