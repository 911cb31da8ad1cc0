//! Pre-images of the grazing set `G = {y1 = 0, y2 = 0, y3 > δ}` on the impact section.
//!
//! The valve's grazing set parametrised by the pressure for the generic
//! [`crate::geometry::preimages()`]: a point `g = (0, 0, y3)` of `G` is integrated backwards
//! (the valve is [`Reversible`](crate::geometry::Reversible)); its j-th backward contact with
//! the seat is a state just before a forward impact from which the orbit reaches `g` after
//! exactly `j` impacts (that impact counted). The parametrisation of `G` by
//! `y3` is refined where consecutive images lie far apart, and each curve is split into
//! branches where it stays broken.

use crate::geometry::{GrazingSet, PreimageOptions};
use crate::valve::Valve;
use crate::Error;
use serde::Serialize;

pub use crate::geometry::Section;

/// Settings of a pre-image computation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PreimageSettings {
    /// Highest pre-image order.
    pub k_max: usize,
    /// Upper end of the parametrisation of `G` (`y3` from just above δ to this).
    pub y3_max: f64,
    /// Initial number of points on `G`.
    pub samples: usize,
    /// Refine where consecutive images are further apart than this (in units of the image's
    /// extent in y2 and of δ in y3).
    pub gap: f64,
    /// Largest number of points on `G` in all.
    pub max_points: usize,
    /// Backward integration time allowed per point.
    pub t_max: f64,
    /// Integration tolerance.
    pub tol: f64,
    /// The section.
    pub section: Section,
}

impl PreimageSettings {
    /// Checks the settings for `valve`: an order from 1 to 12, `y3_max` above δ, 2 to
    /// `max_points` initial samples, `max_points` at most 10⁶.
    pub fn validate(&self, valve: &Valve) -> Result<(), Error> {
        let delta = valve.p.delta;
        if !(self.y3_max.is_finite() && self.y3_max > delta) {
            return Err(Error::setting("y3_max", self.y3_max, "must exceed δ"));
        }
        self.options().validate()
    }

    /// The generic options these settings stand for.
    pub fn options(&self) -> PreimageOptions {
        PreimageOptions {
            k_max: self.k_max,
            samples: self.samples,
            gap: self.gap,
            max_points: self.max_points,
            t_max: self.t_max,
            tol: self.tol,
            section: self.section,
        }
    }

    /// Defaults for a valve with precompression `delta`: `G` up to `y3 = 1.5 δ`.
    pub fn for_delta(delta: f64) -> Self {
        PreimageSettings {
            k_max: 5,
            y3_max: 1.5 * delta,
            samples: 200,
            gap: 0.01,
            max_points: 20_000,
            t_max: 200.0,
            tol: 1e-11,
            section: Section::Impact,
        }
    }
}

/// One point of a pre-image curve: `y = (0, y2 < 0, y3)` just before the impact, or
/// `(y1, 0, y3)`; `g` is the pressure `y3` of the grazing point it reaches.
pub type PreimagePoint = crate::geometry::PreimagePoint<3>;

/// The pre-images of the grazing set of `valve`, orders `1..=k_max`.
pub fn preimages(valve: &Valve, s: &PreimageSettings) -> Result<Vec<PreimagePoint>, Error> {
    s.validate(valve)?;
    let delta = valve.p.delta;
    let point = |g: f64| [0.0, 0.0, g];
    let set = GrazingSet {
        point: &point,
        // From just above δ: the release point itself has no backward orbit.
        lo: delta * (1.0 + 1e-6),
        hi: s.y3_max,
        // The section's free coordinate by the images' extent, the pressure by δ.
        scales: [None, None, Some(delta)],
    };
    crate::geometry::preimages(valve, &set, &s.options())
}
