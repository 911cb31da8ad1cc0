//! `poppet orbit`: the attracting periodic orbit (simulation, then Newton on its section map),
//! with period, impacts per period and Floquet multipliers.

use crate::error::CliResult;
use crate::valve_args::ValveArgs;
use clap::Args;
use poppet::valve::studies::OrbitStudy;
use serde_json::json;

/// Flags of `poppet orbit`.
#[derive(Args, Debug, Clone)]
pub struct OrbitArgs {
    /// Valve parameters.
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Initial state y1,y2,y3 of the simulation that finds the attractor (default 0.1,0,δ).
    #[arg(long, allow_hyphen_values = true)]
    pub y0: Option<String>,
    /// Time discarded before looking for the period.
    #[arg(long, default_value_t = OrbitStudy::default().transient)]
    pub transient: f64,
    /// Window in which the period is looked for.
    #[arg(long, default_value_t = OrbitStudy::default().window)]
    pub window: f64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Checks the flags and the start, without computing.
pub fn check(a: &OrbitArgs) -> CliResult<()> {
    plan(a).map(|_| ())
}

fn plan(a: &OrbitArgs) -> CliResult<(poppet::valve::Valve, OrbitStudy)> {
    let valve = a.valve.valve()?;
    let y0 = match &a.y0 {
        Some(s) => Some(crate::flags::parse_state(s)?),
        None => None,
    };
    let study = OrbitStudy {
        y0,
        transient: a.transient,
        window: a.window,
    };
    study.plan(&valve)?;
    Ok((valve, study))
}

/// Runs `poppet orbit`.
pub fn run(a: &OrbitArgs) -> CliResult<()> {
    let (valve, study) = plan(a)?;
    let orbit = study.compute(&valve)?;
    // The signature: the ordered segments of one period.
    let signature: Vec<String> = if orbit.sticks {
        vec![
            "flight".into(),
            format!("impact ×{}", orbit.impacts_per_period),
            "chatter (summed)".into(),
            "stick".into(),
            "release".into(),
        ]
    } else if orbit.impacts_per_period == 0 {
        vec!["flight".into()]
    } else {
        (0..orbit.impacts_per_period)
            .flat_map(|_| ["flight".to_string(), "impact".to_string()])
            .collect()
    };
    let mut out = json!({
        "q": valve.p.q, "delta": valve.p.delta, "signature": signature,
        "period": orbit.period, "impacts_per_period": orbit.impacts_per_period,
        "sticks": orbit.sticks,
        "multipliers": orbit.multipliers.iter().map(|m| json!([m[0], m[1]])).collect::<Vec<_>>(),
        "stable": orbit.stable, "section": orbit.section, "point": orbit.point,
    });
    crate::physical::attach(
        &mut out,
        &a.valve,
        |u| json!({"period_s": u.s(orbit.period), "frequency_hz": u.hz_of_period(orbit.period)}),
    )?;
    if a.json {
        println!("{out}");
    } else {
        if let Some(ph) = out.get("physical") {
            println!(
                "physical: period {:.6} ms, frequency {:.4} Hz",
                ph["period_s"].as_f64().unwrap_or(f64::NAN) * 1e3,
                ph["frequency_hz"].as_f64().unwrap_or(f64::NAN)
            );
        }
        println!("signature: {}", signature.join(" → "));
        println!(
            "periodic orbit: period {:.10}, {} impact(s) per period{}, {}",
            orbit.period,
            orbit.impacts_per_period,
            if orbit.sticks {
                ", sticks on the seat"
            } else {
                ""
            },
            if orbit.stable { "stable" } else { "unstable" }
        );
        for m in &orbit.multipliers {
            println!(
                "  multiplier {:+.9} {:+.9}i  |μ| = {:.9}",
                m[0],
                m[1],
                m[0].hypot(m[1])
            );
        }
    }
    Ok(())
}
