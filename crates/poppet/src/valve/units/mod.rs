//! Physical units: typed quantities ([`quantity`]) and the map between a physical relief valve
//! and the dimensionless model ([`physical`]), in both directions.
//!
//! The derivation is in [`physical`]; in short, with ω0 = √(s/m), a reference lift X and
//! P = sX/A, the dimensionless variables are y1 = x/X, y2 = ẋ/(Xω0), y3 = p/P, τ = ω0 t and
//!
//! * κ = c/√(sm), δ = x0/X (= set pressure / P), β = E K X/(V ω0 √P), q = Q/(K X √P),
//!
//! where K = Cd π D √(2/ρ) is the orifice coefficient (outflow K·x·√p). The lift scale X is free:
//! the model has the exact symmetry (δ, β, q, y1, y2, y3) → (cδ, β/√c, c^{3/2} q, cy1, cy2, cy3), so
//! one physical valve is a whole curve of dimensionless parameter sets. By default X is fixed by
//! asking for β = 20, the reference value of every chart in poppet, so any valve reads off the
//! reference (q, δ) chart.

pub mod physical;
pub mod quantity;

pub use physical::{LiftDependence, PhysicalValve, Scales, Scaling};

/// The largest valve or study file a shell reads, in bytes (1 MiB: a valve file is a few
/// hundred bytes). A larger input, or one that never ends (`/dev/zero`), is refused after
/// this many bytes instead of being read until memory runs out.
pub const MAX_FILE_BYTES: usize = 1 << 20;
pub use quantity::{
    Area, Damping, Density, Dimension, FlowRate, Frequency, Length, Mass, Pressure, Stiffness,
    Time, Velocity, Volume,
};
