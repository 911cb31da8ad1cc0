//! What an accepted step offers between its ends, whichever stepper took it: the state at any
//! point of the step and one component with its time derivative (DOP853's dense output, a
//! Taylor step's own polynomial). Event location works on this alone.

use super::dense::Dense;
use super::vector::Vector;

/// The state along one accepted step from `t0` to `t0 + h`, at normalised times in [0, 1].
pub trait Interpolant<V> {
    /// Start of the step.
    fn t0(&self) -> f64;
    /// Length of the step.
    fn h(&self) -> f64;
    /// The state at normalised time `theta`.
    fn eval(&self, theta: f64) -> V;
    /// Component `i` at `theta`, with its derivative with respect to time.
    fn component(&self, i: usize, theta: f64) -> (f64, f64);
    /// The time at normalised position `theta`.
    #[inline]
    fn time(&self, theta: f64) -> f64 {
        self.t0() + theta * self.h()
    }
    /// Normalised position of time `t` in the step.
    #[inline]
    fn theta(&self, t: f64) -> f64 {
        (t - self.t0()) / self.h()
    }
}

impl<V: Vector> Interpolant<V> for Dense<V> {
    #[inline]
    fn t0(&self) -> f64 {
        self.t0
    }
    #[inline]
    fn h(&self) -> f64 {
        self.h
    }
    #[inline]
    fn eval(&self, theta: f64) -> V {
        Dense::eval(self, theta)
    }
    #[inline]
    fn component(&self, i: usize, theta: f64) -> (f64, f64) {
        Dense::component(self, i, theta)
    }
}
