//! The valve's Hopf analyses with their recipes: the Hopf points at fixed δ (the equilibrium
//! branch followed in q from `q_min`), and the Hopf curve in (q, δ) (started from q = 10⁻³
//! at the valve's δ, clamped into the range).

use crate::cont::Settings;
use crate::equilibria::hopf::{hopf_points, HopfPoint};
use crate::equilibria::hopf_curve::{hopf_curve, HopfCurve};
use crate::model::Parameters;
use crate::valve::model::{MAX_DELTA, MAX_Q};
use crate::valve::Valve;
use crate::Error;
use serde::{Deserialize, Serialize};

/// The Hopf points of the equilibrium for q in `[q_min, q_max]` at the valve's δ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HopfScan {
    /// Lowest flow rate.
    pub q_min: f64,
    /// Highest flow rate.
    pub q_max: f64,
}

impl HopfScan {
    /// The scan unless told otherwise: q from 10⁻³ to 10³.
    pub const DEFAULT: HopfScan = HopfScan {
        q_min: 1e-3,
        q_max: 1e3,
    };

    /// Checks the range against `valve`: `0 < q_min < q_max`, both valid flow rates.
    pub fn validate(&self, valve: &Valve) -> Result<(), Error> {
        let (lo, hi) = (self.q_min, self.q_max);
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(Error::InvalidRequest(format!(
                "q range: need finite values with min < max, got {lo} and {hi}"
            )));
        }
        valve.with_param("q", lo)?.with_param("q", hi)?;
        Ok(())
    }

    /// The Hopf points, in order of q.
    pub fn compute(&self, valve: &Valve) -> Result<Vec<HopfPoint>, Error> {
        self.validate(valve)?;
        let start = valve.with_param("q", self.q_min)?;
        let settings = Settings::spanning(self.q_min, self.q_max, 0.01);
        Ok(hopf_points(&start, "q", self.q_max, None, &settings)?.0)
    }
}

/// The Hopf curve for δ in `[delta_min, delta_max]` and q up to `q_max`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HopfCurveStudy {
    /// Lowest precompression.
    pub delta_min: f64,
    /// Highest precompression (at most [`MAX_DELTA`]).
    pub delta_max: f64,
    /// Highest flow rate (at most [`MAX_Q`]).
    pub q_max: f64,
}

impl HopfCurveStudy {
    /// The curve unless told otherwise: δ from 10⁻³ to 50, q up to 10⁴.
    pub const DEFAULT: HopfCurveStudy = HopfCurveStudy {
        delta_min: 1e-3,
        delta_max: 50.0,
        q_max: 1e4,
    };

    /// Checks the ranges and returns the valve the curve starts from (q = 10⁻³, δ clamped).
    pub fn start(&self, valve: &Valve) -> Result<Valve, Error> {
        let (lo, hi) = (self.delta_min, self.delta_max);
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(Error::InvalidRequest(format!(
                "δ range: need finite values with min < max, got {lo} and {hi}"
            )));
        }
        if lo <= 0.0 {
            return Err(Error::setting("delta_min", lo, "must be > 0"));
        }
        if hi > MAX_DELTA {
            return Err(Error::setting(
                "delta_max",
                hi,
                &format!("must be at most {MAX_DELTA:e}"),
            ));
        }
        let q = self.q_max;
        if !(q.is_finite() && q > 0.0 && q <= MAX_Q) {
            return Err(Error::setting(
                "q_max",
                q,
                &format!("must be finite, > 0 and at most {MAX_Q:e}"),
            ));
        }
        valve
            .with_param("delta", valve.p.delta.clamp(lo, hi))?
            .with_param("q", 1e-3)
    }

    /// The curve with its Bautin points, folds and ends.
    pub fn compute(&self, valve: &Valve) -> Result<HopfCurve, Error> {
        let start = self.start(valve)?;
        hopf_curve(
            &start,
            "q",
            "delta",
            (0.0, self.q_max),
            (self.delta_min, self.delta_max),
            &Settings::default(),
        )
    }
}

impl crate::study::Study for HopfScan {
    type Model = Valve;
    type Output = Vec<HopfPoint>;
    const KIND: &'static str = "hopf";

    fn execute(
        &self,
        valve: &Valve,
        _: &dyn crate::study::Observer,
    ) -> Result<Vec<HopfPoint>, Error> {
        self.compute(valve)
    }
}

impl crate::study::Study for HopfCurveStudy {
    type Model = Valve;
    type Output = HopfCurve;
    const KIND: &'static str = "hopf-curve";

    fn execute(&self, valve: &Valve, _: &dyn crate::study::Observer) -> Result<HopfCurve, Error> {
        self.compute(valve)
    }
}
