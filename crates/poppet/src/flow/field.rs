//! What the stepper integrates: a vector field that may refuse a state outside its domain.
//!
//! Any closure `Fn(&V) -> Option<V>` is a [`Field`]. A type can implement it directly with
//! an always-inlined [`eval`](Field::eval): the stepper calls the field thirteen times per
//! step, and a closure the optimiser declines to inline costs a call and a trip through
//! memory on every stage (about a sixth of a step on the valve).

/// A vector field `y ↦ f(y)`, or `None` when `y` is outside the field's domain.
pub trait Field<V> {
    /// The field at `y`.
    fn eval(&self, y: &V) -> Option<V>;
}

impl<V, F: Fn(&V) -> Option<V>> Field<V> for F {
    #[inline(always)]
    fn eval(&self, y: &V) -> Option<V> {
        self(y)
    }
}

/// A model's free flight as a [`Field`]: its vector field, refused outside its domain.
#[derive(Debug, Clone, Copy)]
pub struct FreeFlight<'a, M>(pub &'a M);

impl<M: crate::model::VectorField<N>, const N: usize> Field<[f64; N]> for FreeFlight<'_, M> {
    #[inline(always)]
    fn eval(&self, y: &[f64; N]) -> Option<[f64; N]> {
        if self.0.in_domain(y) {
            Some(self.0.rhs(y))
        } else {
            None
        }
    }
}

/// A model's free flight with its variational equations as a [`Field`]: the state and its
/// state-transition matrix, refused outside the model's domain.
#[derive(Debug, Clone, Copy)]
pub struct TangentFlight<'a, M>(pub &'a M);

impl<M: crate::model::ImpactingSystem<N>, const N: usize> Field<super::Tangent<N>>
    for TangentFlight<'_, M>
{
    #[inline(always)]
    fn eval(&self, s: &super::Tangent<N>) -> Option<super::Tangent<N>> {
        if self.0.in_domain(&s.y) {
            Some(super::variational_rhs(self.0, s))
        } else {
            None
        }
    }
}
