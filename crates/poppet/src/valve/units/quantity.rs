//! Typed physical quantities: one newtype per dimension, stored in SI, read from and written to
//! strings such as `"12 mm"` or `"20 l/min"`. A length cannot be passed where a pressure is
//! expected, and a unit string is checked against the quantity's dimension when it is parsed.

use crate::Error;
use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize, Serializer};
use std::fmt;

/// A physical dimension: the SI unit name and the units a file may use for it.
pub trait Dimension {
    /// What the quantity is, for messages ("length").
    const NAME: &'static str;
    /// The SI unit the value is stored in.
    const SI: &'static str;
    /// Accepted unit spellings with their factor to SI.
    const UNITS: &'static [(&'static str, f64)];
}

macro_rules! quantity {
    ($(#[$doc:meta])* $name:ident, $dim:literal, $si:literal, [$(($u:literal, $f:expr)),* $(,)?]) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
        pub struct $name(f64);

        impl $name {
            /// From a value in SI units.
            pub const fn si(value: f64) -> Self {
                $name(value)
            }
            /// The value in SI units.
            pub const fn value(self) -> f64 {
                self.0
            }
            /// The value in the named unit (one of [`Dimension::UNITS`]).
            pub fn in_unit(self, unit: &str) -> Result<f64, Error> {
                Ok(self.0 / factor::<$name>(unit)?)
            }
            /// From a value in the named unit.
            pub fn from_unit(value: f64, unit: &str) -> Result<Self, Error> {
                Ok($name(value * factor::<$name>(unit)?))
            }
        }

        impl Dimension for $name {
            const NAME: &'static str = $dim;
            const SI: &'static str = $si;
            const UNITS: &'static [(&'static str, f64)] = &[$(($u, $f)),*];
        }

        impl std::str::FromStr for $name {
            type Err = Error;
            fn from_str(s: &str) -> Result<Self, Error> {
                parse::<$name>(s).map($name)
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "{} {}", self.0, $si)
            }
        }

        impl Serialize for $name {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(&format!("{} {}", self.0, $si))
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                d.deserialize_any(QuantityVisitor::<$name>(std::marker::PhantomData))
                    .map($name)
            }
        }
    };
}

quantity!(
    /// A length (metres).
    Length, "length", "m",
    [("m", 1.0), ("cm", 1e-2), ("mm", 1e-3), ("um", 1e-6), ("µm", 1e-6)]
);
quantity!(
    /// A mass (kilograms).
    Mass, "mass", "kg",
    [("kg", 1.0), ("g", 1e-3)]
);
quantity!(
    /// A spring rate (newtons per metre).
    Stiffness, "spring rate", "N/m",
    [("N/m", 1.0), ("N/mm", 1e3), ("kN/m", 1e3), ("kN/mm", 1e6)]
);
quantity!(
    /// A viscous damping coefficient (newton seconds per metre).
    Damping, "damping coefficient", "N s/m",
    [("N s/m", 1.0), ("Ns/m", 1.0), ("N*s/m", 1.0), ("kg/s", 1.0)]
);
quantity!(
    /// An area (square metres).
    Area, "area", "m2",
    [("m2", 1.0), ("m^2", 1.0), ("cm2", 1e-4), ("cm^2", 1e-4), ("mm2", 1e-6), ("mm^2", 1e-6)]
);
quantity!(
    /// A density (kilograms per cubic metre).
    Density, "density", "kg/m3",
    [("kg/m3", 1.0), ("kg/m^3", 1.0), ("g/cm3", 1e3), ("g/cm^3", 1e3)]
);
quantity!(
    /// A pressure or a bulk modulus (pascals).
    Pressure, "pressure", "Pa",
    [("Pa", 1.0), ("kPa", 1e3), ("MPa", 1e6), ("GPa", 1e9), ("bar", 1e5)]
);
quantity!(
    /// A volume (cubic metres).
    Volume, "volume", "m3",
    [("m3", 1.0), ("m^3", 1.0), ("l", 1e-3), ("L", 1e-3), ("cm3", 1e-6), ("cm^3", 1e-6), ("ml", 1e-6), ("mL", 1e-6)]
);
quantity!(
    /// A volume flow rate (cubic metres per second).
    FlowRate, "flow rate", "m3/s",
    [("m3/s", 1.0), ("m^3/s", 1.0), ("l/s", 1e-3), ("L/s", 1e-3), ("l/min", 1e-3 / 60.0), ("L/min", 1e-3 / 60.0)]
);
quantity!(
    /// A time (seconds).
    Time, "time", "s",
    [("s", 1.0), ("ms", 1e-3)]
);
quantity!(
    /// A velocity (metres per second).
    Velocity, "velocity", "m/s",
    [("m/s", 1.0), ("mm/s", 1e-3)]
);
quantity!(
    /// A frequency (hertz).
    Frequency, "frequency", "Hz",
    [("Hz", 1.0), ("kHz", 1e3)]
);

/// The SI factor of `unit` for dimension `D`, or an error listing the accepted units.
fn factor<D: Dimension>(unit: &str) -> Result<f64, Error> {
    let unit = unit.trim();
    D::UNITS
        .iter()
        .find(|(u, _)| *u == unit)
        .map(|(_, f)| *f)
        .ok_or_else(|| {
            Error::Units(format!(
                "'{unit}' is not a unit of {} (use one of {})",
                D::NAME,
                accepted::<D>()
            ))
        })
}

fn accepted<D: Dimension>() -> String {
    D::UNITS
        .iter()
        .map(|(u, _)| *u)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Parses `"<number> <unit>"` into SI. The unit is required: a bare number is ambiguous.
fn parse<D: Dimension>(s: &str) -> Result<f64, Error> {
    let s = s.trim();
    let split = s
        .char_indices()
        .find(|(_, c)| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
        .map(|(i, _)| i)
        .unwrap_or(s.len());
    // An exponent letter directly followed by a unit ("5e" is not a number) is caught by parse.
    let (num, unit) = s.split_at(split);
    let value: f64 = num.trim().parse().map_err(|_| {
        Error::Units(format!(
            "'{s}' is not a {}: write a number and a unit, e.g. \"{}\"",
            D::NAME,
            example::<D>()
        ))
    })?;
    if !value.is_finite() {
        return Err(Error::Units(format!("'{s}' is not finite")));
    }
    let unit = unit.trim();
    if unit.is_empty() {
        return Err(Error::Units(format!(
            "'{s}' has no unit: write the {} with one, e.g. \"{}\" (units: {})",
            D::NAME,
            example::<D>(),
            accepted::<D>()
        )));
    }
    Ok(value * factor::<D>(unit)?)
}

fn example<D: Dimension>() -> String {
    format!(
        "1.5 {}",
        D::UNITS
            .get(1)
            .or(D::UNITS.first())
            .map(|u| u.0)
            .unwrap_or(D::SI)
    )
}

struct QuantityVisitor<D>(std::marker::PhantomData<D>);

impl<'de, D: Dimension> Visitor<'de> for QuantityVisitor<D> {
    type Value = f64;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "a {} such as \"{}\" (units: {})",
            D::NAME,
            example::<D>(),
            accepted::<D>()
        )
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
        parse::<D>(v).map_err(E::custom)
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
        parse::<D>(&v.to_string()).map_err(E::custom)
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
        parse::<D>(&v.to_string()).map_err(E::custom)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
        parse::<D>(&v.to_string()).map_err(E::custom)
    }
}
