//! The valve's parameter flags, shared by every command.

use crate::error::CliResult;
use clap::Args;
use poppet::model::{Valve, ValveParams};

/// Parameters of the relief valve (dimensionless).
#[derive(Args, Debug, Clone)]
pub struct ValveArgs {
    /// Pump flow rate q (>= 0).
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    pub q: f64,
    /// Spring precompression δ (> 0).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub delta: f64,
    /// Damping κ (>= 0).
    #[arg(long, default_value_t = 1.25, allow_negative_numbers = true)]
    pub kappa: f64,
    /// Compressibility β (> 0).
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub beta: f64,
    /// Restitution coefficient r in [0, 1).
    #[arg(long, default_value_t = 0.8, allow_negative_numbers = true)]
    pub r: f64,
}

impl ValveArgs {
    /// The validated valve.
    pub fn valve(&self) -> CliResult<Valve> {
        Ok(Valve::new(ValveParams::new(
            self.kappa, self.delta, self.beta, self.q, self.r,
        )?)?)
    }
}
