//! The two-start probe of one valve: the attractor reached from a large excursion (closed at
//! half the opening pressure) and from just beside the equilibrium. Where the first oscillates
//! and the second settles, a stable equilibrium coexists with an oscillation: the region that
//! linear analysis cannot see.

use super::classify::{attractor, Attractor, Class, WindowSettings};
use crate::model::Valve;
use crate::sim::SimOptions;
use crate::Error;

/// The result of probing one parameter point.
#[derive(Debug, Clone)]
pub struct Probe {
    /// The attractor from the large excursion `(0, 0, δ/2)`.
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

/// Probes `valve`: from the large excursion always, and from beside the equilibrium when
/// `near` is set.
pub fn probe(valve: &Valve, opts: &SimOptions, window: &WindowSettings, near: bool) -> Probe {
    let delta = valve.p.delta;
    let far = attractor(valve, [0.0, 0.0, 0.5 * delta], opts, window);
    let near = near.then(|| {
        let y1 = valve.equilibrium_lift();
        attractor(valve, [y1 * 1.001 + 1e-4, 0.0, y1 + delta], opts, window).map(|a| a.class)
    });
    Probe { far, near }
}
