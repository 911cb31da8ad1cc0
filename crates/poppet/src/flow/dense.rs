//! Dense output of one accepted DOP853 step: a 7th-degree interpolant in the nested form of
//! Hairer's `contd8`, evaluated with its time derivative.

use super::vector::Vector;

/// The interpolant of one step from `t0` to `t0 + h`.
#[derive(Debug, Clone, Copy)]
pub struct Dense<V: Vector> {
    /// Start of the step.
    pub t0: f64,
    /// Length of the step.
    pub h: f64,
    /// State at the start of the step.
    pub y0: V,
    /// Nested-form coefficients.
    pub(crate) f: [V; 7],
}

impl<V: Vector> Dense<V> {
    /// Normalised position of time `t` in the step.
    #[inline]
    pub fn theta(&self, t: f64) -> f64 {
        (t - self.t0) / self.h
    }

    /// The time at normalised position `theta`.
    #[inline]
    pub fn time(&self, theta: f64) -> f64 {
        self.t0 + theta * self.h
    }

    /// The interpolated vector at `theta` in [0, 1].
    pub fn eval(&self, theta: f64) -> V {
        let one_m = 1.0 - theta;
        let mut acc = V::zero();
        for k in (0..7).rev() {
            let m = if k % 2 == 0 { theta } else { one_m };
            let mut next = self.f[k];
            next.axpy(1.0, &acc);
            acc = V::zero();
            acc.axpy(m, &next);
        }
        let mut out = self.y0;
        out.axpy(1.0, &acc);
        out
    }

    /// One component at `theta`, with its derivative with respect to time.
    #[inline]
    pub fn component(&self, i: usize, theta: f64) -> (f64, f64) {
        let one_m = 1.0 - theta;
        let mut val = 0.0;
        let mut der = 0.0;
        for k in (0..7).rev() {
            let (m, dm) = if k % 2 == 0 {
                (theta, 1.0)
            } else {
                (one_m, -1.0)
            };
            let inner = self.f[k].get(i) + val;
            der = der * m + inner * dm;
            val = inner * m;
        }
        (self.y0.get(i) + val, der / self.h)
    }
}
