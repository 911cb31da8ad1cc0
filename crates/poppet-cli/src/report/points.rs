//! The report's table of located special points (from the parts' results) and the table of a
//! few of them located again at two tolerances.

use super::html::Block;
use poppet::cont::Special;
use poppet::valve::studies::{Convergence, Diagram};
use serde_json::Value;
use std::collections::BTreeMap;

fn num(v: &Value) -> Option<f64> {
    v.as_f64()
}

fn q_fmt(q: f64) -> String {
    format!("{q:.6}")
}

/// The first Lyapunov coefficient at a Hopf point of the reference valve at flow `q`:
/// (ω, l1), from exact derivatives.
pub(super) fn hopf_l1(q: f64, y: [f64; 3]) -> Option<(f64, f64)> {
    let v = crate::valve_args::ValveArgs {
        q: Some(q),
        ..Default::default()
    }
    .valve()
    .ok()?;
    poppet::equilibria::hopf::first_lyapunov(&v, &y).ok()
}

/// Rows: point, where, q, δ, values.
pub(super) fn special_points_table(
    all: &BTreeMap<String, Value>,
    diagram: Option<&Diagram>,
    conv: Option<&Convergence>,
) -> Block {
    let mut rows: Vec<Vec<String>> = Vec::new();
    let delta = |d: f64| format!("{d}");
    if let Some(b) = all.get("equilibria/branch") {
        for p in b["special"].as_array().into_iter().flatten() {
            if p["kind"] != "hopf" {
                continue;
            }
            let (Some(q), Some(a), Some(b2), Some(c)) = (
                num(&p["q"]),
                num(&p["y"][0]),
                num(&p["y"][1]),
                num(&p["y"][2]),
            ) else {
                continue;
            };
            let extra = match hopf_l1(q, [a, b2, c]) {
                Some((w, l)) => format!(
                    "ω = {w:.6}, l1 = {l:.4e} ({})",
                    if l < 0.0 {
                        "supercritical"
                    } else {
                        "subcritical"
                    }
                ),
                None => String::new(),
            };
            rows.push(vec![
                "Hopf point of the equilibrium".into(),
                "equilibrium branch".into(),
                q_fmt(q),
                delta(10.0),
                format!("y1 = {a:.6}; {extra}"),
            ]);
        }
    }
    if let Some(d) = diagram {
        for p in d
            .smooth
            .iter()
            .filter(|p| p.label == Some(Special::Grazing))
        {
            rows.push(vec![
                "grazing of the Hopf cycle".into(),
                "smooth cycle branch".into(),
                q_fmt(p.param),
                delta(10.0),
                format!("period {:.6}, max lift {:.6}", p.period, p.max_position),
            ]);
        }
        for (k, pts) in d.impacting.iter().chain(d.doubled.iter()) {
            for p in pts
                .iter()
                .filter(|p| p.label == Some(Special::PeriodDoubling))
            {
                rows.push(vec![
                    "period doubling".into(),
                    format!("period-{k} impacting branch"),
                    q_fmt(p.param),
                    delta(10.0),
                    format!("period {:.6}, |y2| at impact {:.6}", p.period, p.amplitude),
                ]);
            }
        }
    }
    if let Some(c) = all.get("equilibria/hopf-curve") {
        for p in c["bautin"].as_array().into_iter().flatten() {
            rows.push(vec![
                "Bautin point (l1 = 0)".into(),
                "Hopf curve".into(),
                num(&p["q"]).map(q_fmt).unwrap_or_default(),
                num(&p["delta"]).map(q_fmt).unwrap_or_default(),
                num(&p["omega"])
                    .map(|w| format!("ω = {w:.6}"))
                    .unwrap_or_default(),
            ]);
        }
    }
    if let Some(s) = all.get("chart") {
        let mut seen = Vec::new();
        for c in s["curves"].as_array().into_iter().flatten() {
            for p in c["special"].as_array().into_iter().flatten() {
                let kind = p["kind"].as_str().unwrap_or("?");
                if kind == "bautin" || seen.contains(&kind.to_string()) {
                    continue;
                }
                seen.push(kind.to_string());
                let what = match kind {
                    "hopf-grazing" => "the grazing curve meets the Hopf curve",
                    "fold-ends-at-bautin" => "the fold of cycles ends (at the Bautin point)",
                    other => other,
                };
                rows.push(vec![
                    what.into(),
                    format!("chart, {} curve", c["kind"].as_str().unwrap_or("?")),
                    num(&p["q"]).map(q_fmt).unwrap_or_default(),
                    num(&p["delta"]).map(q_fmt).unwrap_or_default(),
                    String::new(),
                ]);
            }
        }
    }
    if let Some(c) = conv {
        for r in c
            .rows
            .iter()
            .filter(|r| r.point == poppet::valve::studies::LocatedPoint::StickingEnd)
        {
            if let Some(Ok(q)) = r.q.last() {
                rows.push(vec![
                    "end of sticking".into(),
                    "chatter orbits from release".into(),
                    q_fmt(*q),
                    delta(r.delta),
                    String::new(),
                ]);
            }
        }
    }
    Block::Table {
        head: ["special point", "located on", "q", "δ", "values there"]
            .map(String::from)
            .to_vec(),
        rows,
    }
}

/// Rows: point, δ, q at each tolerance, change.
pub(super) fn convergence_table(c: &Convergence) -> Block {
    let mut head = vec!["point".to_string(), "δ".to_string()];
    head.extend(c.study.tolerances.iter().map(|t| format!("q at tol {t:e}")));
    head.push("change".into());
    let rows = c
        .rows
        .iter()
        .map(|r| {
            let mut row = vec![r.point.describe().to_string(), format!("{}", r.delta)];
            row.extend(r.q.iter().map(|q| match q {
                Ok(q) => format!("{q:.10}"),
                Err(_) => "failed".into(),
            }));
            row.push(r.spread().map(|s| format!("{s:.1e}")).unwrap_or_default());
            row
        })
        .collect();
    Block::Table { head, rows }
}
