//! The physical relief valve and its map to and from the dimensionless model.
//!
//! # Derivation
//!
//! A poppet of mass m on a spring of rate s, precompressed by x0, with viscous damping c, is
//! pushed open by the chamber pressure p (gauge, above the tank) acting on the seat area A:
//!
//! ```text
//! m ẍ + c ẋ + s (x + x0) = A p                      (Newton, while x > 0)
//! (V/E) ṗ = Q − K x √p,   K = Cd π D √(2/ρ)         (mass balance in the chamber)
//! ```
//!
//! The chamber of volume V holds fluid of bulk modulus E (hoses included, as an effective value);
//! the pump delivers Q; the outflow through the curtain area πDx of a seat of diameter D, with
//! discharge coefficient Cd and density ρ, is Cd πDx √(2p/ρ) = K x √p. Put
//! x = X y1, p = P y3, t = τ/ω0 with ω0 = √(s/m). Dividing Newton's law by sX,
//!
//! ```text
//! y1'' + (c/(m ω0)) y1' + y1 + x0/X = (A P/(s X)) y3,
//! ```
//!
//! and P = sX/A makes the pressure coefficient one. The mass balance becomes
//! y3' = (E K X/(V ω0 √P)) · (Q/(K X √P) − y1 √y3). Hence
//!
//! ```text
//! κ = c/√(s m),  δ = x0/X,  β = E K X/(V ω0 √P),  q = Q/(K X √P),
//! ```
//!
//! and r is the restitution coefficient itself. δ = x0/X is also the set (cracking) pressure
//! s x0/A in units of P. Velocities scale with X ω0, flow with K X √P, frequencies with ω0/(2π).
//!
//! # The free scale
//!
//! Only ω0 and P = sX/A are forced; the lift scale X is free. Changing it by a factor 1/c maps
//! (δ, β, q) to (cδ, β/√c, c^{3/2} q) and the state to (c y1, c y2, c y3): an exact symmetry of the
//! dimensionless equations, impact law included. [`Scaling::Beta`] (the default, β = 20) picks the
//! X that gives that β, which from β ∝ √X is X = (β V ω0 √s / (E K √A))²; [`Scaling::Lift`] fixes
//! X directly.

use super::quantity::{
    Area, Damping, Density, FlowRate, Frequency, Length, Mass, Pressure, Stiffness, Time, Velocity,
    Volume,
};
use crate::valve::{LiftShape, ValveParams};
use crate::Error;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The reference β of poppet's charts, the default of [`Scaling`].
pub const REFERENCE_BETA: f64 = 20.0;

/// A physical relief valve, as read from a valve file (TOML with unit strings).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicalValve {
    /// A label for reports.
    #[serde(default)]
    pub name: Option<String>,
    /// The moving part.
    pub poppet: Poppet,
    /// The seat and orifice.
    pub seat: Seat,
    /// The fluid.
    pub fluid: Fluid,
    /// The chamber upstream of the valve.
    pub chamber: Chamber,
    /// The pump.
    pub pump: Pump,
    /// How the free lift scale is fixed.
    #[serde(default)]
    pub scaling: Scaling,
}

/// Poppet, spring and damper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Poppet {
    /// Moving mass (poppet plus a third of the spring).
    pub mass: Mass,
    /// Spring rate.
    pub spring_rate: Stiffness,
    /// Spring precompression when the poppet is on the seat.
    pub precompression: Length,
    /// Viscous damping coefficient.
    pub damping: Damping,
    /// Coefficient of restitution at the seat, in [0, 1).
    pub restitution: f64,
    /// Upper lift stop (the largest lift); none when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_lift: Option<Length>,
    /// Coefficient of restitution at the upper stop, in [0, 1); the seat's when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_restitution: Option<f64>,
}

/// The seat: pressure-loaded area and orifice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Seat {
    /// Seat diameter D (orifice perimeter πD).
    pub diameter: Length,
    /// Pressure-loaded area; πD²/4 when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area: Option<Area>,
    /// Discharge coefficient Cd of the orifice, in (0, 1].
    pub discharge_coefficient: f64,
    /// How the pressure-loaded area and the discharge coefficient change with the lift;
    /// constant when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_dependence: Option<LiftDependence>,
}

/// The pressure-loaded area and the discharge coefficient as quadratics in the lift `x`,
/// relative to their values on the seat: `A(x)/A = 1 + area[0] (x/u) + area[1] (x/u)²` and
/// `Cd(x)/Cd = 1 + discharge[0] (x/u) + discharge[1] (x/u)²`, the lift measured in the unit
/// `u` = `lift_unit` (e.g. `"mm"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiftDependence {
    /// The unit the lift is measured in by the coefficients (a length unit).
    pub lift_unit: String,
    /// Area coefficients per `lift_unit` and per `lift_unit²`.
    #[serde(default)]
    pub area: [f64; 2],
    /// Discharge coefficients per `lift_unit` and per `lift_unit²`.
    #[serde(default)]
    pub discharge: [f64; 2],
}

impl LiftDependence {
    /// The dimensionless shape for the lift scale `x_scale` (metres): each coefficient of
    /// degree `k` times `(X / u)^k`.
    pub fn shape(&self, x_scale: f64) -> Result<LiftShape, Error> {
        let u = Length::from_unit(1.0, &self.lift_unit)
            .map_err(|e| Error::Units(format!("seat.lift_dependence.lift_unit: {e}")))?
            .value();
        let f = x_scale / u;
        let sh = LiftShape {
            area: [self.area[0] * f, self.area[1] * f * f],
            discharge: [self.discharge[0] * f, self.discharge[1] * f * f],
        };
        sh.validate()?;
        Ok(sh)
    }

    /// The physical coefficients of a dimensionless shape, the lift in `lift_unit`.
    pub fn of_shape(sh: &LiftShape, x_scale: f64, lift_unit: &str) -> Result<Self, Error> {
        let u = Length::from_unit(1.0, lift_unit)?.value();
        let f = u / x_scale;
        Ok(LiftDependence {
            lift_unit: lift_unit.to_string(),
            area: [sh.area[0] * f, sh.area[1] * f * f],
            discharge: [sh.discharge[0] * f, sh.discharge[1] * f * f],
        })
    }
}

/// Fluid properties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Density ρ.
    pub density: Density,
    /// Effective bulk modulus E of fluid and hoses.
    pub bulk_modulus: Pressure,
}

/// The chamber upstream of the valve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chamber {
    /// Volume V.
    pub volume: Volume,
}

/// The pump.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pump {
    /// Delivered flow Q.
    pub flow: FlowRate,
}

/// How the free lift scale X is fixed: `[scaling]` with `beta = …` or `lift = "…"`, one of
/// the two.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ScalingTable", into = "ScalingTable")]
pub enum Scaling {
    /// X such that the dimensionless β takes this value (default [`REFERENCE_BETA`]).
    Beta(f64),
    /// X given directly.
    Lift(Length),
}

/// `[scaling]` as written in a valve file.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScalingTable {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    beta: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    lift: Option<Length>,
}

impl TryFrom<ScalingTable> for Scaling {
    type Error = String;
    fn try_from(t: ScalingTable) -> Result<Self, String> {
        match (t.beta, t.lift) {
            (Some(b), None) => Ok(Scaling::Beta(b)),
            (None, Some(x)) => Ok(Scaling::Lift(x)),
            (Some(_), Some(_)) => {
                Err("[scaling] fixes the lift scale once: give beta or lift, not both".into())
            }
            (None, None) => Err("[scaling] needs beta or lift".into()),
        }
    }
}

impl From<Scaling> for ScalingTable {
    fn from(s: Scaling) -> Self {
        match s {
            Scaling::Beta(b) => ScalingTable {
                beta: Some(b),
                lift: None,
            },
            Scaling::Lift(x) => ScalingTable {
                beta: None,
                lift: Some(x),
            },
        }
    }
}

impl Default for Scaling {
    fn default() -> Self {
        Scaling::Beta(REFERENCE_BETA)
    }
}

/// The reference scales of one valve: multiply a dimensionless value by its scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Scales {
    /// Lift scale X (y1 = x/X).
    pub lift: Length,
    /// Pressure scale P = sX/A (y3 = p/P).
    pub pressure: Pressure,
    /// Time scale 1/ω0 (τ = ω0 t).
    pub time: Time,
    /// Velocity scale X ω0 (y2 = ẋ/(X ω0)).
    pub velocity: Velocity,
    /// Flow scale K X √P (q = Q/(K X √P)).
    pub flow: FlowRate,
    /// ω0/(2π): a dimensionless angular frequency ω is ω times this in hertz.
    pub frequency: Frequency,
}

fn positive(name: &str, v: f64) -> Result<(), Error> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::Units(format!(
            "{name} must be positive and finite, got {v}"
        )))
    }
}

impl PhysicalValve {
    /// Checks every quantity's range (positive where it must be, Cd in (0, 1], r in [0, 1)).
    pub fn validate(&self) -> Result<(), Error> {
        let p = &self.poppet;
        positive("poppet.mass", p.mass.value())?;
        positive("poppet.spring_rate", p.spring_rate.value())?;
        positive("poppet.precompression", p.precompression.value())?;
        if !(p.damping.value().is_finite() && p.damping.value() >= 0.0) {
            return Err(Error::Units(format!(
                "poppet.damping must be >= 0 and finite, got {}",
                p.damping.value()
            )));
        }
        if !(p.restitution.is_finite() && (0.0..1.0).contains(&p.restitution)) {
            return Err(Error::Units(format!(
                "poppet.restitution must be in [0, 1), got {}",
                p.restitution
            )));
        }
        if let Some(y) = p.max_lift {
            positive("poppet.max_lift", y.value())?;
        }
        if let Some(r) = p.stop_restitution {
            if !(r.is_finite() && (0.0..1.0).contains(&r)) {
                return Err(Error::Units(format!(
                    "poppet.stop_restitution must be in [0, 1), got {r}"
                )));
            }
        }
        positive("seat.diameter", self.seat.diameter.value())?;
        if let Some(a) = self.seat.area {
            positive("seat.area", a.value())?;
        }
        let cd = self.seat.discharge_coefficient;
        if !(cd.is_finite() && cd > 0.0 && cd <= 1.0) {
            return Err(Error::Units(format!(
                "seat.discharge_coefficient must be in (0, 1], got {cd}"
            )));
        }
        positive("fluid.density", self.fluid.density.value())?;
        positive("fluid.bulk_modulus", self.fluid.bulk_modulus.value())?;
        positive("chamber.volume", self.chamber.volume.value())?;
        let q = self.pump.flow.value();
        if !(q.is_finite() && q >= 0.0) {
            return Err(Error::Units(format!(
                "pump.flow must be >= 0 and finite, got {q}"
            )));
        }
        match self.scaling {
            Scaling::Beta(b) => positive("scaling.beta", b)?,
            Scaling::Lift(x) => positive("scaling.lift", x.value())?,
        }
        Ok(())
    }

    /// Natural angular frequency ω0 = √(s/m) in rad/s.
    pub fn omega0(&self) -> f64 {
        (self.poppet.spring_rate.value() / self.poppet.mass.value()).sqrt()
    }

    /// The pressure-loaded seat area A.
    pub fn seat_area(&self) -> Area {
        self.seat
            .area
            .unwrap_or_else(|| Area::si(PI * self.seat.diameter.value().powi(2) / 4.0))
    }

    /// Orifice coefficient K = Cd π D √(2/ρ): the outflow is K·x·√p (SI units).
    pub fn orifice_coefficient(&self) -> f64 {
        self.seat.discharge_coefficient
            * PI
            * self.seat.diameter.value()
            * (2.0 / self.fluid.density.value()).sqrt()
    }

    /// Set (cracking) pressure s·x0/A.
    pub fn set_pressure(&self) -> Pressure {
        Pressure::si(
            self.poppet.spring_rate.value() * self.poppet.precompression.value()
                / self.seat_area().value(),
        )
    }

    /// The lift scale X fixed by [`Self::scaling`].
    pub fn lift_scale(&self) -> Result<Length, Error> {
        self.validate()?;
        Ok(match self.scaling {
            Scaling::Lift(x) => x,
            Scaling::Beta(beta) => {
                let w0 = self.omega0();
                let s = self.poppet.spring_rate.value();
                let x = beta * self.chamber.volume.value() * w0 * s.sqrt()
                    / (self.fluid.bulk_modulus.value()
                        * self.orifice_coefficient()
                        * self.seat_area().value().sqrt());
                Length::si(x * x)
            }
        })
    }

    /// The reference scales of this valve.
    pub fn scales(&self) -> Result<Scales, Error> {
        let x = self.lift_scale()?.value();
        let w0 = self.omega0();
        let p = self.poppet.spring_rate.value() * x / self.seat_area().value();
        Ok(Scales {
            lift: Length::si(x),
            pressure: Pressure::si(p),
            time: Time::si(1.0 / w0),
            velocity: Velocity::si(x * w0),
            flow: FlowRate::si(self.orifice_coefficient() * x * p.sqrt()),
            frequency: Frequency::si(w0 / (2.0 * PI)),
        })
    }

    /// The dimensionless parameters (κ, δ, β, q, r, and the upper stop) and the scales they are measured in.
    pub fn dimensionless(&self) -> Result<(ValveParams, Scales), Error> {
        let sc = self.scales()?;
        let (m, s) = (self.poppet.mass.value(), self.poppet.spring_rate.value());
        let kappa = self.poppet.damping.value() / (s * m).sqrt();
        let delta = self.poppet.precompression.value() / sc.lift.value();
        let beta = self.fluid.bulk_modulus.value() * self.orifice_coefficient() * sc.lift.value()
            / (self.chamber.volume.value() * self.omega0() * sc.pressure.value().sqrt());
        let q = self.pump.flow.value() / sc.flow.value();
        // Values so far apart that a scale overflows give no dimensionless valve: say so in
        // the file's terms, not as a NaN parameter.
        let scales = [
            sc.lift.value(),
            sc.pressure.value(),
            sc.flow.value(),
            self.omega0(),
        ];
        if !scales
            .iter()
            .chain(&[kappa, delta, beta, q])
            .all(|v| v.is_finite())
        {
            return Err(Error::Units(
                "the valve file's values are too far apart for poppet's model: its lift, \
                 pressure or flow scale overflows (check mass, spring_rate, damping, \
                 precompression, the seat, bulk_modulus, volume and flow for a unit or \
                 exponent slip)"
                    .into(),
            ));
        }
        let mut params = ValveParams::new(kappa, delta, beta, q, self.poppet.restitution)?;
        params.lift_max = self.poppet.max_lift.map(|l| l.value() / sc.lift.value());
        params.r_stop = self.poppet.stop_restitution;
        params.shape = match &self.seat.lift_dependence {
            Some(l) => Some(l.shape(sc.lift.value())?),
            None => None,
        };
        params.validate()?;
        Ok((params, sc))
    }

    /// The physical valve that has the dimensionless parameters `p` in this valve's scales: mass,
    /// spring rate, seat, fluid and lift scale are kept; damping, precompression, chamber volume,
    /// pump flow and restitution are solved for. The inverse of [`Self::dimensionless`].
    pub fn with_dimensionless(&self, p: &ValveParams) -> Result<PhysicalValve, Error> {
        p.validate()?;
        let sc = self.scales()?;
        let (m, s) = (self.poppet.mass.value(), self.poppet.spring_rate.value());
        let x = sc.lift.value();
        let volume = self.fluid.bulk_modulus.value() * self.orifice_coefficient() * x
            / (p.beta * self.omega0() * sc.pressure.value().sqrt());
        let mut v = self.clone();
        v.poppet.damping = Damping::si(p.kappa * (s * m).sqrt());
        v.poppet.precompression = Length::si(p.delta * x);
        v.poppet.restitution = p.r;
        v.poppet.max_lift = p.lift_max.map(|y| Length::si(y * x));
        v.poppet.stop_restitution = p.r_stop;
        v.seat.lift_dependence = match &p.shape {
            Some(sh) => {
                let unit = self
                    .seat
                    .lift_dependence
                    .as_ref()
                    .map_or("mm", |l| l.lift_unit.as_str());
                Some(LiftDependence::of_shape(sh, x, unit)?)
            }
            None => None,
        };
        v.chamber.volume = Volume::si(volume);
        v.pump.flow = FlowRate::si(p.q * sc.flow.value());
        v.scaling = Scaling::Lift(sc.lift);
        Ok(v)
    }
}

impl Scales {
    /// Dimensionless flow q of a physical pump flow.
    pub fn q_of(&self, flow: FlowRate) -> f64 {
        flow.value() / self.flow.value()
    }
    /// Dimensionless δ of a set (cracking) pressure.
    pub fn delta_of_set_pressure(&self, p: Pressure) -> f64 {
        p.value() / self.pressure.value()
    }
    /// Pump flow of a dimensionless q.
    pub fn flow_of(&self, q: f64) -> FlowRate {
        FlowRate::si(q * self.flow.value())
    }
    /// Lift of a dimensionless y1.
    pub fn lift_of(&self, y1: f64) -> Length {
        Length::si(y1 * self.lift.value())
    }
    /// Velocity of a dimensionless y2.
    pub fn velocity_of(&self, y2: f64) -> Velocity {
        Velocity::si(y2 * self.velocity.value())
    }
    /// Pressure of a dimensionless y3 (or set pressure of a δ).
    pub fn pressure_of(&self, y3: f64) -> Pressure {
        Pressure::si(y3 * self.pressure.value())
    }
    /// Time of a dimensionless τ.
    pub fn time_of(&self, tau: f64) -> Time {
        Time::si(tau * self.time.value())
    }
    /// Frequency of a dimensionless angular frequency ω.
    pub fn frequency_of(&self, omega: f64) -> Frequency {
        Frequency::si(omega * self.frequency.value())
    }
    /// Frequency of a dimensionless period T (ω = 2π/T).
    pub fn frequency_of_period(&self, period: f64) -> Frequency {
        Frequency::si(2.0 * PI / period * self.frequency.value())
    }
}
