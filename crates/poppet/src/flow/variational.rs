//! States carrying their state-transition matrix Φ (Φ' = J(y) Φ), so every flow segment
//! yields its Jacobian. Error control acts on the state only, so the steps are those of the
//! plain run.

use super::vector::Vector;
use crate::model::ImpactingSystem;

/// A state `y` with the state-transition matrix `phi = dy(t)/dy(t0)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tangent<const N: usize> {
    /// The state.
    pub y: [f64; N],
    /// The state-transition matrix, `phi[i][j] = d y_i / d y0_j`.
    pub phi: [[f64; N]; N],
}

impl<const N: usize> Tangent<N> {
    /// A state with the identity as its transition matrix.
    pub fn identity(y: [f64; N]) -> Self {
        let mut phi = [[0.0; N]; N];
        for (i, row) in phi.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        Tangent { y, phi }
    }
}

impl<const N: usize> Vector for Tangent<N> {
    const LEN: usize = N + N * N;
    const CONTROLLED: usize = N;

    #[inline]
    fn zero() -> Self {
        Tangent {
            y: [0.0; N],
            phi: [[0.0; N]; N],
        }
    }

    #[inline]
    fn axpy(&mut self, a: f64, x: &Self) {
        for i in 0..N {
            self.y[i] += a * x.y[i];
            for j in 0..N {
                self.phi[i][j] += a * x.phi[i][j];
            }
        }
    }

    #[inline]
    fn get(&self, i: usize) -> f64 {
        if i < N {
            self.y[i]
        } else {
            let k = i - N;
            self.phi[k / N][k % N]
        }
    }

    fn all_finite(&self) -> bool {
        self.y.iter().all(|v| v.is_finite()) && self.phi.iter().flatten().all(|v| v.is_finite())
    }
}

/// The right-hand side of the variational system of a model's free flow.
pub fn variational_rhs<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    s: &Tangent<N>,
) -> Tangent<N> {
    let f = model.rhs(&s.y);
    let jac = model.jacobian(&s.y);
    let mut dphi = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            let mut acc = 0.0;
            for k in 0..N {
                acc += jac[i][k] * s.phi[k][j];
            }
            dphi[i][j] = acc;
        }
    }
    Tangent { y: f, phi: dphi }
}
