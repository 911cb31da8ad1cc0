//! `poppet chart`: the designer's stability chart in (q, δ): the Hopf curve (super- and
//! subcritical parts), the grazing curve and the period-doubling curves of the period-1
//! impacting orbit, over the brute-force map with coexistence probed, with regions labelled.

use crate::error::{CliError, CliResult};
use crate::figures;
use crate::map::{self, MapArgs};
use crate::output::{prepare_dir, Table};
use crate::valve_args::ValveArgs;
use clap::Args;
use poppet::cont::Settings;
use poppet::equilibria::hopf_curve::hopf_curve;
use poppet::model::Parameters;
use poppet::orbits::branch::hopf_cycle_grazing;
use poppet::orbits::curves::{curve, Condition};
use poppet::orbits::{attracting_orbit, continue_orbit, OrbitKind, Section};
use poppet::sim::SimOptions;
use poppet::sweep::WindowSettings;
use serde_json::json;
use std::path::PathBuf;

/// Flags of `poppet chart`.
#[derive(Args, Debug, Clone)]
pub struct ChartArgs {
    /// Valve parameters (κ, β, r; q and δ are the chart's axes).
    #[command(flatten)]
    pub valve: ValveArgs,
    /// Flow range A:B.
    #[arg(
        long = "q-range",
        default_value = "0.05:12",
        allow_hyphen_values = true
    )]
    pub q_range: String,
    /// Precompression range C:D.
    #[arg(
        long = "delta-range",
        default_value = "1:20",
        allow_hyphen_values = true
    )]
    pub delta_range: String,
    /// Map resolution (n × n points).
    #[arg(long, default_value_t = 100)]
    pub n: usize,
    /// Output folder (chart.png/svg, curves CSV, summary.json, the map in map/).
    #[arg(long, default_value = "out/chart")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn range(s: &str, name: &str) -> CliResult<(f64, f64)> {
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

/// A named curve of the chart: kind, points (q, δ), special points.
pub type ChartCurve = (String, Vec<(f64, f64)>, Vec<(String, f64, f64)>);

/// Runs `poppet chart`.
pub fn run(a: &ChartArgs) -> CliResult<()> {
    let (q0, q1) = range(&a.q_range, "q-range")?;
    let (d0, d1) = range(&a.delta_range, "delta-range")?;
    if a.n < 2 || a.n > 2000 {
        return Err(CliError(format!("--n {}: choose 2 to 2000", a.n)));
    }
    let base = a.valve.valve()?;
    prepare_dir(&a.out)?;
    let clock = std::time::Instant::now();
    let (curves, warnings) = chart_curves(&base, (q0, q1), (d0, d1))?;
    for w in &warnings {
        eprintln!("poppet: warning: {w}");
    }

    let curves_wall = clock.elapsed().as_secs_f64();
    // The brute-force map with coexistence probed.
    let map_dir = a.out.join("map");
    let m = MapArgs {
        valve: None,
        q: Some(format!("{q0}:{q1}:{}", a.n)),
        delta: Some(format!("{d0}:{d1}:{}", a.n)),
        kappa: Some(base.p.kappa.to_string()),
        beta: Some(base.p.beta.to_string()),
        r: Some(base.p.r.to_string()),
        transient: 100.0,
        window: 50.0,
        tol: 1e-8,
        probe: true,
        shard: None,
        out: map_dir.clone(),
        quiet: a.quiet,
        no_figures: true,
        json: false,
    };
    map::compute_map(&m)?;
    let (study, cells) = map::load(&map_dir)?;
    let wall = clock.elapsed().as_secs_f64();
    // `part` numbers the curves, so two curves of one kind stay apart.
    let mut t = Table::create(&a.out.join("curves.csv"), &["curve", "q", "delta", "part"])?;
    for (k, (name, pts, _)) in curves.iter().enumerate() {
        for (q, d) in pts {
            t.row([name.clone(), q.to_string(), d.to_string(), k.to_string()])?;
        }
    }
    t.finish()?;
    figures::chart(&a.out, &study, &cells, &curves, (q0, q1), (d0, d1))?;
    let mut summary = json!({
        "poppet_version": env!("CARGO_PKG_VERSION"),
        "parameters": base.param_list().into_iter().filter(|(n, _)| *n != "q" && *n != "delta").collect::<std::collections::BTreeMap<_, _>>(),
        "q_range": [q0, q1], "delta_range": [d0, d1], "n": a.n,
        "curves_wall_s": curves_wall, "wall_s": wall,
        "curves": curves.iter().map(|(k, pts, sp)| json!({
            "kind": if k.starts_with("hopf") { "hopf" } else { k.as_str() },
            "part": k,
            "points": pts.iter().map(|(q, d)| json!({"q": q, "delta": d})).collect::<Vec<_>>(),
            "special": sp.iter().map(|(k, q, d)| json!({"kind": k, "q": q, "delta": d})).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    });
    crate::physical::write_summary(&a.out, &mut summary, &a.valve)?;
    if a.json {
        println!("{summary}");
    } else {
        println!(
            "chart: {} curves in {curves_wall:.2} s, map {}×{} in {:.2} s, written to {}",
            curves.len(),
            a.n,
            a.n,
            wall - curves_wall,
            a.out.display()
        );
    }
    Ok(())
}

/// The chart's curves over `q` × `δ` for the valve `base`: the Hopf curve (super- and
/// subcritical parts, Bautin points), the grazing curve of the Hopf cycle and the
/// period-doubling curves of the period-1 impacting orbit. Curves that cannot be started are
/// left out with a warning.
pub fn chart_curves(
    base: &poppet::model::Valve,
    (q0, q1): (f64, f64),
    (d0, d1): (f64, f64),
) -> CliResult<(Vec<ChartCurve>, Vec<String>)> {
    let mut warnings = Vec::new();
    let o = SimOptions::at_tolerance(1e-10);
    let mut curves: Vec<ChartCurve> = Vec::new();
    // Hopf curve, split into super- and subcritical parts.
    let dm = 0.5 * (d0 + d1);
    let hc = hopf_curve(
        &base.with_param("delta", dm)?.with_param("q", 1e-3)?,
        "q",
        "delta",
        (0.0, 1e4),
        (d0, d1),
        &Settings::default(),
    )?;
    let val = |p: &poppet::equilibria::hopf::HopfPoint, n: &str| {
        p.parameters
            .iter()
            .find(|(k, _)| k == n)
            .map(|v| v.1)
            .unwrap_or(f64::NAN)
    };
    for (name, kind) in [
        ("hopf-supercritical", "supercritical"),
        ("hopf-subcritical", "subcritical"),
    ] {
        let pts: Vec<(f64, f64)> = hc
            .points
            .iter()
            .filter(|p| p.kind.name() == kind)
            .map(|p| (val(p, "q"), val(p, "delta")))
            .collect();
        if !pts.is_empty() {
            let sp = hc
                .bautin
                .iter()
                .map(|b| ("bautin".to_string(), val(b, "q"), val(b, "delta")))
                .collect();
            curves.push((name.into(), pts, sp));
        }
    }
    // Grazing curve of the Hopf cycle, started at the middle δ.
    let grazing = (|| -> CliResult<ChartCurve> {
        let v = base.with_param("delta", dm)?;
        let g = hopf_cycle_grazing(&v.with_param("q", 1e-3)?, "q", 1e3, 1e-3, &o)?;
        let c = smooth_curve(&v, Condition::Grazing, &g, (d0, d1), &o)?;
        Ok((
            "grazing".into(),
            c.iter().map(|p| (p.p1, p.p2)).collect(),
            Vec::new(),
        ))
    })();
    match grazing {
        Ok(c) => curves.push(c),
        Err(e) => warnings.push(format!("no grazing curve ({e})")),
    }
    // Period-doubling curves of the period-1 impacting orbit found at a moderate flow.
    let pd = (|| -> CliResult<Vec<ChartCurve>> {
        let v = base.with_param("delta", dm)?;
        let qs = [0.2, 0.3, 0.15, 0.4].map(|f| q0 + f * (q1 - q0));
        for qt in qs {
            let m = v.with_param("q", qt)?;
            let Ok(orb) = attracting_orbit(&m, [0.1, 0.0, dm], &o, &WindowSettings::default())
            else {
                continue;
            };
            if orb.sticks || orb.section != Section::Impact || orb.impacts_per_period != 1 {
                continue;
            }
            let mut out = Vec::new();
            for to in [1e-3, 1e3] {
                let s = Settings {
                    step: 0.02,
                    max_step: 0.2,
                    stop_at: vec!["period-doubling".into()],
                    ..Settings::default()
                };
                let Ok(b) = continue_orbit(
                    &m,
                    OrbitKind::Impacting(1),
                    &[orb.point[0], orb.point[1], orb.point[2]],
                    "q",
                    to,
                    &o,
                    &s,
                ) else {
                    continue;
                };
                let Some(p) = b
                    .last()
                    .filter(|p| p.label.as_deref() == Some("period-doubling"))
                else {
                    continue;
                };
                if let Ok(c) = curve(
                    &v.with_param("q", p.param)?,
                    OrbitKind::Impacting(1),
                    Condition::PeriodDoubling,
                    &[p.state[0], p.state[1], p.state[2]],
                    "q",
                    "delta",
                    (0.0, 1e4),
                    (d0, d1),
                    &o,
                    &Settings {
                        step: 0.05,
                        max_step: 0.5,
                        ..Settings::default()
                    },
                ) {
                    out.push((
                        "period-doubling".to_string(),
                        c.iter().map(|p| (p.p1, p.p2)).collect(),
                        Vec::new(),
                    ));
                }
            }
            return Ok(out);
        }
        Ok(Vec::new())
    })();
    match pd {
        Ok(cs) => curves.extend(cs),
        Err(e) => warnings.push(format!("no period-doubling curve ({e})")),
    }
    // The fold of cycles, above the Bautin point (δ ≈ 30.3 for the reference valve).
    if d1 > 31.0 {
        let df = 0.5 * (d0.max(31.0) + d1);
        let fold = (|| -> CliResult<ChartCurve> {
            let v = base.with_param("delta", df)?;
            let f = poppet::orbits::curves::fold_of_hopf_cycles(
                &v.with_param("q", 1e-3)?,
                "q",
                1e3,
                &o,
            )?;
            let c = smooth_curve(&v, Condition::Fold, &f, (d0, d1), &o)?;
            Ok((
                "fold".into(),
                c.iter().map(|p| (p.p1, p.p2)).collect(),
                c.iter()
                    .filter(|p| p.label.as_deref() == Some("bautin"))
                    .map(|p| ("fold-ends-at-bautin".to_string(), p.p1, p.p2))
                    .collect(),
            ))
        })();
        match fold {
            Ok(c) => curves.push(c),
            Err(e) => warnings.push(format!("no fold curve ({e})")),
        }
    }
    // Where sticking ends: located at 16 values of δ where chatter with sticking exists.
    let (s0, s1) = (d0.max(12.0), d1);
    if s1 > s0 {
        let values: Vec<f64> = (0..16).map(|i| s0 + (s1 - s0) * i as f64 / 15.0).collect();
        let release = |m: &poppet::model::Valve| [0.0, 0.0, m.p.delta];
        match poppet::orbits::sticking::sticking_onset_curve(
            base,
            "q",
            "delta",
            &values,
            &[0.0025, 0.001, 0.0005],
            0.05,
            &release,
            &o,
        ) {
            Ok(pts) if pts.len() >= 2 => curves.push(("sticking-onset".into(), pts, Vec::new())),
            Ok(_) => warnings.push("no sticking-onset curve (no sticking found)".into()),
            Err(e) => warnings.push(format!("no sticking-onset curve ({e})")),
        }
    }
    // Where the grazing curve meets the Hopf curve: beyond it the cycle grazes at flows above
    // the Hopf point, so a large impacting oscillation coexists with the stable equilibrium.
    let mut hopf_sorted: Vec<(f64, f64)> = curves
        .iter()
        .filter(|c| c.0.starts_with("hopf"))
        .flat_map(|c| c.1.iter().copied())
        .collect();
    hopf_sorted.sort_by(|a, b| a.1.total_cmp(&b.1));
    for c in curves.iter_mut().filter(|c| c.0 == "grazing") {
        for (q, d) in poppet::orbits::curves::crossings(&c.1, &hopf_sorted) {
            c.2.push(("hopf-grazing".to_string(), q, d));
        }
    }
    Ok((curves, warnings))
}

/// The two-parameter curve in (q, δ) of `condition` for smooth cycles, started from the
/// one-parameter point `p` of `v`'s branch, over δ ∈ `range`.
fn smooth_curve(
    v: &poppet::model::Valve,
    condition: Condition,
    p: &poppet::orbits::OrbitPoint,
    range: (f64, f64),
    o: &SimOptions,
) -> CliResult<Vec<poppet::orbits::curves::CurvePoint>> {
    Ok(curve(
        &v.with_param("q", p.param)?,
        OrbitKind::Smooth,
        condition,
        &[p.state[0], p.state[1], p.state[2]],
        "q",
        "delta",
        (0.0, 1e4),
        range,
        o,
        &Settings {
            step: 0.05,
            max_step: 1.0,
            ..Settings::default()
        },
    )?)
}
