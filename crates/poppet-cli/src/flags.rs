//! Flag values that several commands take alike: ranges `A:B`, initial states `y1,y2,y3`, the
//! stepper of the free flights.

use crate::error::{CliError, CliResult};

/// A range as its flag's text, `A:B`.
pub fn range_text((a, b): (f64, f64)) -> String {
    format!("{a}:{b}")
}

/// A range flag `A:B` with finite `A < B` (`name` is the flag, for the message).
pub fn range(s: &str, name: &str) -> CliResult<(f64, f64)> {
    let bad = || CliError(format!("--{name} '{s}': expected A:B with A < B"));
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let (a, b): (f64, f64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if !(a.is_finite() && b.is_finite() && a < b) {
        return Err(bad());
    }
    Ok((a, b))
}

/// Parses `a,b,c` into a state.
pub fn parse_state(s: &str) -> CliResult<[f64; 3]> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(CliError(format!(
            "--y0 needs three comma-separated numbers y1,y2,y3, got '{s}'"
        )));
    }
    let mut y = [0.0; 3];
    for (i, p) in parts.iter().enumerate() {
        y[i] = p
            .parse::<f64>()
            .map_err(|_| CliError(format!("--y0: '{p}' is not a number")))?;
    }
    Ok(y)
}

/// The `--flights` choices (see [`poppet::flow::Method`]).
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flights {
    /// The faster stepper for the model (Taylor where the model has series).
    Auto,
    /// DOP853 always.
    Dop853,
    /// Taylor steps wherever the model has series.
    Taylor,
}

impl Flights {
    /// The library's method.
    pub fn method(self) -> poppet::flow::Method {
        match self {
            Flights::Auto => poppet::flow::Method::Auto,
            Flights::Dop853 => poppet::flow::Method::Dop853,
            Flights::Taylor => poppet::flow::Method::Taylor,
        }
    }
}
