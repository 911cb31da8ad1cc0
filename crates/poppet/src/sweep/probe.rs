//! The two-start probe of one parameter point: the attractor reached from a large excursion
//! and, optionally, the class reached from just beside the equilibrium. Where the first
//! oscillates and the second settles, a stable equilibrium coexists with an oscillation: the
//! region that linear analysis cannot see. The model supplies both starts (for the valve:
//! `valve::studies::map::valve_starts`).

use super::classify::{attractor, Attractor, Class, WindowSettings};
use crate::model::ImpactingSystem;
use crate::sim::SimOptions;
use crate::Error;

/// The result of probing one parameter point.
#[derive(Debug, Clone)]
pub struct Probe {
    /// The attractor from the large excursion.
    pub far: Result<Attractor, Error>,
    /// The class reached from beside the equilibrium, when asked for.
    pub near: Option<Result<Class, Error>>,
}

impl Probe {
    /// A stable equilibrium coexists with an oscillation.
    pub fn coexistence(&self) -> bool {
        matches!(self.near, Some(Ok(Class::Equilibrium)))
            && self
                .far
                .as_ref()
                .map(|a| a.class != Class::Equilibrium)
                .unwrap_or(false)
    }
}

/// Probes `model`: from the large excursion `far` always, and from `near` (a state beside
/// the equilibrium) when given.
pub fn probe<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    far: [f64; N],
    near: Option<[f64; N]>,
    opts: &SimOptions,
    window: &WindowSettings,
) -> Probe {
    let far = attractor(model, far, opts, window);
    let near = near.map(|y| attractor(model, y, opts, window).map(|a| a.class));
    Probe { far, near }
}
