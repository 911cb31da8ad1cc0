//! The vector-space operations the stepper needs, implemented for plain states `[f64; N]`
//! and, in [`super::variational`], for states carrying their state-transition matrix.

/// A fixed-size vector the stepper can integrate. The first [`CONTROLLED`](Vector::CONTROLLED)
/// components are subject to error control; further components (a state-transition matrix,
/// say) are carried along on the same steps.
pub trait Vector: Copy {
    /// Number of components in all.
    const LEN: usize;
    /// Number of leading components under error control.
    const CONTROLLED: usize;
    /// The zero vector.
    fn zero() -> Self;
    /// `self += a * x`.
    fn axpy(&mut self, a: f64, x: &Self);
    /// Component `i` (`i < LEN`).
    fn get(&self, i: usize) -> f64;
    /// Whether every component is finite.
    fn all_finite(&self) -> bool;
}

impl<const N: usize> Vector for [f64; N] {
    const LEN: usize = N;
    const CONTROLLED: usize = N;

    #[inline]
    fn zero() -> Self {
        [0.0; N]
    }

    #[inline]
    fn axpy(&mut self, a: f64, x: &Self) {
        for i in 0..N {
            self[i] += a * x[i];
        }
    }

    #[inline]
    fn get(&self, i: usize) -> f64 {
        self[i]
    }

    #[inline]
    fn all_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}
