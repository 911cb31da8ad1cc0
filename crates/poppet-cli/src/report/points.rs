//! The report's table of located special points (from the parts' results) and the table of a
//! few of them located again at two tolerances.

use super::html::Block;
use super::Results;
use poppet::cont::Special;
use poppet::valve::studies::Convergence;

fn q_fmt(q: f64) -> String {
    format!("{q:.6}")
}

/// The first Lyapunov coefficient at a Hopf point of the reference valve at flow `q`:
/// (ω, l1), from exact derivatives.
pub(super) fn hopf_l1(q: f64, y: [f64; 3]) -> Option<(f64, f64)> {
    let v = poppet::valve::Valve::new(poppet::valve::ValveParams {
        q,
        ..Default::default()
    })
    .ok()?;
    poppet::equilibria::hopf::first_lyapunov(&v, &y).ok()
}

/// Rows: point, where, q, δ, values.
pub(super) fn special_points_table(r: &Results, conv: Option<&Convergence>) -> Block {
    let mut rows: Vec<Vec<String>> = Vec::new();
    let delta = |d: f64| format!("{d}");
    for p in r
        .branch
        .iter()
        .flat_map(|b| b.special())
        .filter(|p| p.label == Some(Special::Hopf))
    {
        let (q, y) = (p.value, p.y);
        let extra = match hopf_l1(q, y) {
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
            format!("y1 = {:.6}; {extra}", y[0]),
        ]);
    }
    if let Some(d) = &r.diagram {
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
    for p in r.hopf_curve.iter().flat_map(|c| &c.bautin) {
        rows.push(vec![
            "Bautin point (l1 = 0)".into(),
            "Hopf curve".into(),
            q_fmt(p.param("q")),
            q_fmt(p.param("delta")),
            format!("ω = {:.6}", p.omega),
        ]);
    }
    let mut seen = Vec::new();
    for c in r
        .chart
        .iter()
        .flat_map(|c| &c.curves)
        .flat_map(|c| &c.curves)
    {
        for p in &c.special {
            let kind = p.kind.name();
            if kind == "bautin" || seen.contains(&kind) {
                continue;
            }
            seen.push(kind);
            let what = match kind {
                "hopf-grazing" => "the grazing curve meets the Hopf curve",
                "fold-ends-at-bautin" => "the fold of cycles ends (at the Bautin point)",
                other => other,
            };
            rows.push(vec![
                what.into(),
                format!("chart, {} curve", c.kind.family()),
                q_fmt(p.q),
                q_fmt(p.delta),
                String::new(),
            ]);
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
