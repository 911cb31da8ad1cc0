//! The Hopf curve in (q, δ) with its super- and subcritical parts, Bautin points and ends.

use super::common::*;
use crate::{RenderError, RenderResult};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

pub(super) fn draw_hopf<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    curve: &poppet::equilibria::hopf_curve::HopfCurve,
) -> RenderResult<()> {
    use poppet::equilibria::hopf::{HopfKind, HopfPoint};
    let value = |p: &HopfPoint, n: &str| {
        p.parameters
            .iter()
            .find(|(k, _)| k == n)
            .map(|v| v.1)
            .unwrap_or(f64::NAN)
    };
    let qd = |p: &HopfPoint| (value(p, "q"), value(p, "delta"));
    root.fill(&WHITE).map_err(fig_err)?;
    let (_, q_hi) = range(curve.points.iter().map(|p| value(p, "q")).chain([0.0]));
    let (_, d_hi) = range(curve.points.iter().map(|p| value(p, "delta")).chain([0.0]));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..q_hi, 0.0..d_hi)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .x_desc("flow rate q")
        .y_desc("precompression δ")
        .figure_axes()
        .draw()
        .map_err(fig_err)?;
    // Runs of equal kind, drawn solid (supercritical) or dashed (subcritical).
    let mut runs: Vec<(HopfKind, Vec<(f64, f64)>)> = Vec::new();
    for p in &curve.points {
        match runs.last_mut() {
            Some((k, pts)) if *k == p.kind => pts.push(qd(p)),
            _ => {
                let mut pts = runs
                    .last()
                    .map(|(_, v)| vec![*v.last().unwrap()])
                    .unwrap_or_default();
                pts.push(qd(p));
                runs.push((p.kind, pts));
            }
        }
    }
    let style = |k: &str| {
        let ((r, g, b), _, label) = super::palette::curve_style(k).expect("a curve kind");
        (RGBColor(r, g, b), label)
    };
    let ((sup, sup_label), (sub, sub_label)) =
        (style("hopf-supercritical"), style("hopf-subcritical"));
    let (mut sup_labelled, mut sub_labelled) = (false, false);
    for (kind, pts) in runs {
        if kind == HopfKind::Supercritical {
            let s = chart
                .draw_series(LineSeries::new(pts, sup.stroke_width(3)))
                .map_err(fig_err)?;
            if !sup_labelled {
                s.label(sup_label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], sup.stroke_width(3))
                });
                sup_labelled = true;
            }
        } else {
            let s = chart
                .draw_series(DashedLineSeries::new(pts, 10, 6, sub.stroke_width(3)))
                .map_err(fig_err)?;
            if !sub_labelled {
                s.label(sub_label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], sub.stroke_width(3))
                });
                sub_labelled = true;
            }
        }
    }
    for b in &curve.bautin {
        let (q, d) = qd(b);
        chart
            .draw_series([EmptyElement::at((q, d))
                + Circle::new((0, 0), 7, BLACK.filled())
                + Text::new(
                    format!("Bautin (q = {q:.3}, δ = {d:.3})"),
                    (10, -18),
                    ("sans-serif", 15),
                )])
            .map_err(fig_err)?;
    }
    for ps in &curve.ends {
        let get = |n: &str| {
            ps.iter()
                .find(|(k, _)| k == n)
                .map(|v| v.1)
                .unwrap_or(f64::NAN)
        };
        let (q, d) = (get("q"), get("delta"));
        let text = if q == 0.0 {
            format!("end at q = 0, δ = {d:.4}")
        } else {
            format!("range end δ = {d:.3}")
        };
        // Labels near the right edge go to the left of their marker.
        // Labels near the right edge go to the left of their marker, those on the q axis above it
        // (clear of the tick labels).
        let offset = if q > 0.7 * q_hi {
            (-150, 8)
        } else if d < 0.05 * d_hi {
            (10, -22)
        } else {
            (10, 4)
        };
        chart
            .draw_series([EmptyElement::at((q, d))
                + Rectangle::new([(-5, -5), (5, 5)], BLACK.filled())
                + Text::new(text, offset, ("sans-serif", 14))])
            .map_err(fig_err)?;
    }
    // Region labels: the equilibrium is stable to the right of the curve (larger flow).
    chart
        .draw_series([
            Text::new(
                "unstable equilibrium: self-oscillation",
                (0.04 * q_hi, 0.93 * d_hi),
                ("sans-serif", 16),
            ),
            Text::new(
                "stable equilibrium",
                (0.62 * q_hi, 0.12 * d_hi),
                ("sans-serif", 16),
            ),
        ])
        .map_err(fig_err)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(fig_err)?;
    root.present().map_err(fig_err)
}

/// Writes `hopf_curve.{png,svg}` into `dir`: the Hopf curve in the (q, δ) plane with its
/// super- and subcritical parts, Bautin points and ends.
pub fn hopf_curve(
    dir: &Path,
    valve: &poppet::valve::Valve,
    curve: &poppet::equilibria::hopf_curve::HopfCurve,
) -> RenderResult<()> {
    register_font();
    if curve.points.is_empty() {
        return Err(RenderError("figure: the curve has no points".into()));
    }
    let p = valve.p;
    let title = format!(
        "Hopf curve of the relief valve (κ = {}, β = {})",
        p.kappa, p.beta
    );
    png_and_svg!(dir, "hopf_curve", (1100, 800), draw_hopf(&title, curve))
}
