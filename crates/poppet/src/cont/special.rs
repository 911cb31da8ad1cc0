//! The kinds of special point a branch can carry: one enum for every continuation in poppet,
//! written in tables and JSON as its kebab-case name (`period-doubling`, `sticking-onset`, ...).

use serde::{Deserialize, Serialize};

/// What a special point of a branch is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Special {
    /// The branch turns back in its parameter (a saddle-node).
    Fold,
    /// A pair of eigenvalues of an equilibrium crosses the imaginary axis.
    Hopf,
    /// The first Lyapunov coefficient vanishes on a Hopf curve.
    Bautin,
    /// A Floquet multiplier passes through −1.
    PeriodDoubling,
    /// A complex pair of Floquet multipliers crosses the unit circle.
    Torus,
    /// The orbit touches the impact surface with zero normal speed.
    Grazing,
    /// The branch left the box it was bounded to.
    Boundary,
    /// A curve's defining quantity vanished (the curve ends there).
    Vanishing,
    /// An impacting orbit begins to stick on the surface.
    StickingOnset,
}

impl Special {
    /// Every kind, in declaration order.
    pub const ALL: [Special; 9] = [
        Special::Fold,
        Special::Hopf,
        Special::Bautin,
        Special::PeriodDoubling,
        Special::Torus,
        Special::Grazing,
        Special::Boundary,
        Special::Vanishing,
        Special::StickingOnset,
    ];

    /// The kebab-case name used in tables, JSON and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Special::Fold => "fold",
            Special::Hopf => "hopf",
            Special::Bautin => "bautin",
            Special::PeriodDoubling => "period-doubling",
            Special::Torus => "torus",
            Special::Grazing => "grazing",
            Special::Boundary => "boundary",
            Special::Vanishing => "vanishing",
            Special::StickingOnset => "sticking-onset",
        }
    }
}

impl std::fmt::Display for Special {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Special {
    type Err = crate::Error;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Special::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                crate::Error::InvalidRequest(format!(
                    "unknown special point '{s}' (one of {})",
                    Special::ALL.map(Special::name).join(", ")
                ))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_through_text_and_json() {
        for k in Special::ALL {
            assert_eq!(k.name().parse::<Special>().unwrap(), k);
            assert_eq!(serde_json::to_string(&k).unwrap(), format!("\"{k}\""));
        }
        assert!("folds".parse::<Special>().is_err());
    }
}
