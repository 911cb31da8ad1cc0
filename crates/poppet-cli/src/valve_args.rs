//! The valve's parameter flags, shared by every command: dimensionless values, or a physical
//! valve file (`--valve`) whose dimensionless values the flags may override one by one.

use crate::error::{CliError, CliResult};
use clap::Args;
use poppet::valve::units::{PhysicalValve, Scales};
use poppet::valve::{LiftShape, Valve, ValveParams};
use std::path::{Path, PathBuf};

/// Parameters of the relief valve (dimensionless, or from a physical valve file).
#[derive(Args, Debug, Clone, Default)]
pub struct ValveArgs {
    /// A physical valve file (TOML with units, see examples/): sets κ, δ, β, q and r, and adds
    /// results in physical units (mm, bar, Hz, m/s, l/min) to every summary.
    #[arg(long, value_name = "FILE")]
    pub valve: Option<PathBuf>,
    /// Pump flow rate q >= 0 [default: 2, or the valve file's].
    #[arg(long, allow_negative_numbers = true)]
    pub q: Option<f64>,
    /// Spring precompression δ > 0 [default: 10, or the valve file's].
    #[arg(long, allow_negative_numbers = true)]
    pub delta: Option<f64>,
    /// Damping κ >= 0 [default: 1.25, or the valve file's].
    #[arg(long, allow_negative_numbers = true)]
    pub kappa: Option<f64>,
    /// Compressibility β > 0 [default: 20, or the valve file's].
    #[arg(long, allow_negative_numbers = true)]
    pub beta: Option<f64>,
    /// Restitution coefficient r in [0, 1) [default: 0.8, or the valve file's].
    #[arg(long, allow_negative_numbers = true)]
    pub r: Option<f64>,
    /// The upper stop and the lift shape.
    #[command(flatten)]
    pub extras: ValveExtras,
}

/// The valve's parameters beyond the paper's five: the upper lift stop and the lift-dependent
/// area and discharge (fixed values; shared by every command that takes a valve, `map` too).
#[derive(Args, Debug, Clone, Default)]
pub struct ValveExtras {
    /// Upper lift stop: the lift y1 is limited to at most this (dimensionless) [default: no
    /// stop, or the valve file's max_lift].
    #[arg(long, value_name = "Y", allow_negative_numbers = true)]
    pub lift_max: Option<f64>,
    /// Restitution at the upper stop, in [0, 1) [default: r].
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub r_stop: Option<f64>,
    /// Lift-dependent pressure-loaded area A(y1) = 1 + a1 y1 + a2 y1², as `a1,a2`
    /// [default: 0,0, or the valve file's]
    #[arg(long, value_name = "A1,A2", value_delimiter = ',', num_args = 1..=2, allow_negative_numbers = true)]
    pub area: Option<Vec<f64>>,
    /// Lift-dependent discharge coefficient C(y1) = 1 + c1 y1 + c2 y1², as `c1,c2`
    /// [default: 0,0, or the valve file's]
    #[arg(long, value_name = "C1,C2", value_delimiter = ',', num_args = 1..=2, allow_negative_numbers = true)]
    pub discharge: Option<Vec<f64>>,
}

impl ValveExtras {
    /// `base` with these flags over its stop and shape.
    fn over(&self, base: ValveParams) -> ValveParams {
        ValveParams {
            lift_max: self.lift_max.or(base.lift_max),
            r_stop: self.r_stop.or(base.r_stop),
            shape: match (&self.area, &self.discharge, base.shape) {
                (None, None, base) => base,
                (a, d, base) => {
                    let b = base.unwrap_or_default();
                    Some(LiftShape {
                        area: a.as_deref().map_or(b.area, pair),
                        discharge: d.as_deref().map_or(b.discharge, pair),
                    })
                }
            },
            ..base
        }
    }
}

/// Two coefficients from a flag's one or two values (a missing second one is 0).
fn pair(v: &[f64]) -> [f64; 2] {
    [
        v.first().copied().unwrap_or(0.0),
        v.get(1).copied().unwrap_or(0.0),
    ]
}

/// The reference parameters (the library's: κ = 1.25, δ = 10, β = 20, q = 2, r = 0.8).
pub fn reference() -> ValveParams {
    ValveParams::default()
}

/// Reads an input file (`what`: "valve file", "study file") of at most
/// [`MAX_FILE_BYTES`](poppet::valve::units::MAX_FILE_BYTES); a larger one, or one that never
/// ends, is refused after that many bytes.
pub fn read_input(path: &Path, what: &str) -> CliResult<String> {
    use std::io::Read;
    let limit = poppet::valve::units::MAX_FILE_BYTES;
    let cant = |e: std::io::Error| CliError(format!("cannot read {what} {}: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(cant)?;
    let mut bytes = Vec::new();
    file.take(limit as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(cant)?;
    if bytes.len() > limit {
        return Err(CliError(format!(
            "{what} {} is larger than {} KiB: not a {what}",
            path.display(),
            limit / 1024
        )));
    }
    String::from_utf8(bytes)
        .map_err(|_| CliError(format!("{what} {} is not UTF-8 text", path.display())))
}

/// Reads and checks a physical valve file; TOML errors carry the line and column.
pub fn load_physical(path: &Path) -> CliResult<PhysicalValve> {
    let text = read_input(path, "valve file")?;
    let v: PhysicalValve = toml::from_str(&text)
        .map_err(|e| CliError(format!("valve file {}", CliError::toml(path, &text, &e))))?;
    v.validate()
        .map_err(|e| CliError(format!("valve file {}: {e}", path.display())))?;
    Ok(v)
}

impl ValveArgs {
    /// The physical valve and its scales, when `--valve` is given.
    pub fn physical(&self) -> CliResult<Option<(PhysicalValve, Scales)>> {
        match &self.valve {
            None => Ok(None),
            Some(path) => {
                let v = load_physical(path)?;
                let sc = v.scales()?;
                Ok(Some((v, sc)))
            }
        }
    }

    /// The parameters before validation: flags over the valve file over the reference.
    pub fn params(&self) -> CliResult<ValveParams> {
        let base = match &self.valve {
            None => reference(),
            Some(path) => load_physical(path)?.dimensionless()?.0,
        };
        Ok(self.extras.over(ValveParams {
            kappa: self.kappa.unwrap_or(base.kappa),
            delta: self.delta.unwrap_or(base.delta),
            beta: self.beta.unwrap_or(base.beta),
            q: self.q.unwrap_or(base.q),
            r: self.r.unwrap_or(base.r),
            ..base
        }))
    }

    /// The validated valve.
    pub fn valve(&self) -> CliResult<Valve> {
        let p = self.params()?;
        p.validate()?;
        Ok(Valve::new(p)?)
    }
}
