//! Results in physical units: the `physical` block of every summary when a valve file is given
//! (`--valve`).

use crate::error::CliResult;
use crate::valve_args::ValveArgs;
use poppet::valve::units::{PhysicalValve, Scales};
use serde_json::{json, Value};

/// One value in a unit, for JSON.
fn u(v: Result<f64, poppet::Error>) -> Value {
    v.map(|x| json!(x)).unwrap_or(Value::Null)
}

/// The reference scales and headline numbers of a valve, in engineering units.
pub fn scales_json(v: &PhysicalValve, sc: &Scales) -> Value {
    json!({
        "valve": v.name,
        "set_pressure_bar": u(v.set_pressure().in_unit("bar")),
        "pump_flow_l_per_min": u(v.pump.flow.in_unit("l/min")),
        "natural_frequency_hz": sc.frequency.value(),
        "scales": {
            "lift_mm": u(sc.lift.in_unit("mm")),
            "pressure_bar": u(sc.pressure.in_unit("bar")),
            "time_ms": u(sc.time.in_unit("ms")),
            "velocity_m_per_s": sc.velocity.value(),
            "flow_l_per_min": u(sc.flow.in_unit("l/min")),
            "note": "multiply a dimensionless value by its scale: lift y1, pressure y3 (and δ, the set pressure), time τ, velocity y2, flow q; a dimensionless angular frequency ω is ω·f0 Hz with f0 = natural_frequency_hz",
        },
    })
}

/// Converters from dimensionless values to engineering units, for command-specific reports.
pub struct Units<'a>(pub &'a Scales);

impl Units<'_> {
    /// y1 → mm.
    pub fn mm(&self, y1: f64) -> f64 {
        y1 * self.0.lift.value() * 1e3
    }
    /// y3 → bar.
    pub fn bar(&self, y3: f64) -> f64 {
        y3 * self.0.pressure.value() / 1e5
    }
    /// y2 → m/s.
    pub fn m_per_s(&self, y2: f64) -> f64 {
        y2 * self.0.velocity.value()
    }
    /// τ → s.
    pub fn s(&self, tau: f64) -> f64 {
        tau * self.0.time.value()
    }
    /// q → l/min.
    pub fn l_per_min(&self, q: f64) -> f64 {
        q * self.0.flow.value() * 6e4
    }
    /// Angular frequency ω → Hz.
    pub fn hz(&self, omega: f64) -> f64 {
        omega * self.0.frequency.value()
    }
    /// Physical values of labelled points (objects with any of q, delta, period, omega, y):
    /// flow, set pressure, frequency, lift and pressure.
    pub fn points(&self, points: &[Value]) -> Value {
        let conv: Vec<Value> = points
            .iter()
            .map(|p| {
                let mut o = serde_json::Map::new();
                if let Some(k) = p.get("kind").or_else(|| p.get("label")) {
                    o.insert("kind".into(), k.clone());
                }
                let f = |k: &str| p.get(k).and_then(Value::as_f64);
                if let Some(q) = f("q") {
                    o.insert("flow_l_per_min".into(), json!(self.l_per_min(q)));
                }
                if let Some(d) = f("delta") {
                    o.insert("set_pressure_bar".into(), json!(self.bar(d)));
                }
                if let Some(t) = f("period") {
                    o.insert("frequency_hz".into(), json!(self.hz_of_period(t)));
                }
                if let Some(w) = f("omega") {
                    o.insert("frequency_hz".into(), json!(self.hz(w)));
                }
                Value::Object(o)
            })
            .collect();
        json!({ "points": conv })
    }
    /// Period T → Hz.
    pub fn hz_of_period(&self, period: f64) -> f64 {
        self.hz(2.0 * std::f64::consts::PI / period)
    }
}

/// Attaches the physical block of the summary's labelled points (see [`attach_points`]) and
/// writes the summary to `dir/summary.json`.
pub fn write_summary(
    dir: &std::path::Path,
    summary: &mut Value,
    args: &ValveArgs,
) -> CliResult<()> {
    attach_points(summary, args)?;
    crate::output::write_json(&dir.join("summary.json"), summary)
}

/// [`attach`] with the physical values of the summary's labelled points.
fn attach_points(summary: &mut Value, args: &ValveArgs) -> CliResult<()> {
    let points = summary_points(summary);
    attach(summary, args, |u| u.points(&points))
}

/// The labelled points of a summary (`special`, else `points`), for [`Units::points`].
fn summary_points(summary: &Value) -> Vec<Value> {
    summary
        .get("special")
        .or_else(|| summary.get("points"))
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default()
}

/// Adds `physical` (scales plus what `extra` computes) to a summary when `--valve` was given.
pub fn attach(
    summary: &mut Value,
    args: &ValveArgs,
    extra: impl FnOnce(&Units) -> Value,
) -> CliResult<()> {
    let Some((v, sc)) = args.physical()? else {
        return Ok(());
    };
    let mut block = scales_json(&v, &sc);
    let more = extra(&Units(&sc));
    if let (Value::Object(b), Value::Object(m)) = (&mut block, more) {
        b.extend(m);
    }
    if let Value::Object(s) = summary {
        s.insert("physical".into(), block);
    }
    Ok(())
}
