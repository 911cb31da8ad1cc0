//! The stepper of a free flight: Taylor steps where the field has series and the method asks
//! for them, DOP853 elsewhere (and wherever a series is not available), behind one interface.

use super::dense::Dense;
use super::interpolant::Interpolant;
use super::stepper::{Dop853, Step, StepperOptions};
use super::taylor::{Polynomial, SeriesField, Taylor};
use crate::Error;
use serde::{Deserialize, Serialize};

/// Which stepper takes the free flights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The faster of the two at the tolerance, for models with series (Taylor at every
    /// tolerance measured, 1e-6 to 1e-12); DOP853 for models without.
    #[default]
    Auto,
    /// DOP853 always.
    Dop853,
    /// Taylor steps wherever the model has series.
    Taylor,
}

/// The interpolant of a flight step, from either stepper.
#[derive(Debug, Clone, Copy)]
pub enum FlightDense<const N: usize> {
    /// DOP853's dense output.
    Dop(Dense<[f64; N]>),
    /// A Taylor step's polynomial.
    Series(Polynomial<N>),
}

impl<const N: usize> Interpolant<[f64; N]> for FlightDense<N> {
    #[inline]
    fn t0(&self) -> f64 {
        match self {
            FlightDense::Dop(d) => d.t0,
            FlightDense::Series(p) => p.t0,
        }
    }
    #[inline]
    fn h(&self) -> f64 {
        match self {
            FlightDense::Dop(d) => d.h,
            FlightDense::Series(p) => p.h,
        }
    }
    #[inline]
    fn eval(&self, theta: f64) -> [f64; N] {
        match self {
            FlightDense::Dop(d) => d.eval(theta),
            FlightDense::Series(p) => p.eval(theta),
        }
    }
    #[inline]
    fn component(&self, i: usize, theta: f64) -> (f64, f64) {
        match self {
            FlightDense::Dop(d) => d.component(i, theta),
            FlightDense::Series(p) => p.component(i, theta),
        }
    }
}

/// The flight stepper: DOP853, with a Taylor stepper in front of it when asked for.
#[derive(Debug, Clone)]
pub struct FlightStepper<const N: usize> {
    /// The DOP853 stepper (all steps where there is no series).
    pub dop: Dop853<[f64; N]>,
    /// The Taylor stepper, if the method uses it.
    pub taylor: Option<Taylor<N>>,
    series_last: bool,
}

impl<const N: usize> FlightStepper<N> {
    /// A stepper for `method` (for [`Method::Auto`] and [`Method::Taylor`] alike: Taylor
    /// steps are tried first and DOP853 takes a step where the field has no series).
    pub fn new(opts: StepperOptions, method: Method) -> Self {
        FlightStepper {
            dop: Dop853::new(opts),
            taylor: match method {
                Method::Dop853 => None,
                Method::Auto | Method::Taylor => Some(Taylor::new(opts)),
            },
            series_last: false,
        }
    }

    /// One accepted step from `(t, y)` (with `fy = f(y)`), not past `t_max`; `h` is the
    /// DOP853 trial length (a Taylor step chooses its own).
    pub fn advance<F: SeriesField<N>>(
        &mut self,
        f: &F,
        t: f64,
        y: &[f64; N],
        fy: &[f64; N],
        h: f64,
        t_max: f64,
    ) -> Result<Step<[f64; N]>, Error> {
        if let Some(ts) = &mut self.taylor {
            if let Some(step) = ts.advance(f, t, y, fy, t_max)? {
                self.series_last = true;
                return Ok(step);
            }
        }
        self.series_last = false;
        self.dop.advance(f, t, y, fy, h, t_max)
    }

    /// For a Taylor step (the last one), a bound on the second time derivative of component
    /// `i` over it; `None` after a DOP853 step.
    pub fn series_bound(&self, step: &Step<[f64; N]>, i: usize) -> Option<f64> {
        match (&self.taylor, self.series_last) {
            (Some(ts), true) => Some(ts.second_derivative_bound(i, step.h)),
            _ => None,
        }
    }

    /// The polynomial of the last step, if it was a Taylor step (cheap to compute).
    pub fn series_dense(&self, step: &Step<[f64; N]>) -> Option<Polynomial<N>> {
        match (&self.taylor, self.series_last) {
            (Some(ts), true) => Some(ts.dense(step)),
            _ => None,
        }
    }

    /// The interpolant of the last step; `None` if a DOP853 dense stage leaves the domain.
    pub fn dense<F: SeriesField<N>>(
        &mut self,
        f: &F,
        step: &Step<[f64; N]>,
    ) -> Option<FlightDense<N>> {
        match self.series_dense(step) {
            Some(p) => Some(FlightDense::Series(p)),
            None => self.dop.dense(f, step).map(FlightDense::Dop),
        }
    }

    /// Vector-field evaluations of both steppers.
    pub fn nfev(&self) -> u64 {
        self.dop.nfev + self.taylor.as_ref().map_or(0, |t| t.nfev)
    }

    /// Rejected (DOP853) or halved (Taylor) trial steps of both.
    pub fn rejected(&self) -> u64 {
        self.dop.rejected + self.taylor.as_ref().map_or(0, |t| t.rejected)
    }

    /// Taylor steps taken.
    pub fn series_steps(&self) -> u64 {
        self.taylor.as_ref().map_or(0, |t| t.accepted)
    }
}
