//! A two-parameter curve in (q, δ), with the Hopf curve for reference.

use super::common::*;
use crate::{RenderError, RenderResult};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

pub(super) fn draw_curves<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    name: &str,
    c: &[poppet::orbits::curves::CurvePoint],
    hopf: Option<&poppet::equilibria::hopf_curve::HopfCurve>,
) -> RenderResult<()> {
    let value = |p: &poppet::equilibria::hopf::HopfPoint, n: &str| {
        p.parameters
            .iter()
            .find(|(k, _)| k == n)
            .map(|v| v.1)
            .unwrap_or(f64::NAN)
    };
    root.fill(&WHITE).map_err(fig_err)?;
    let (_, q_hi) = range(c.iter().map(|p| p.p1).chain([0.0]));
    let (d_lo, d_hi) = range(c.iter().map(|p| p.p2));
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{name} curve of the relief valve"),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..q_hi, d_lo.max(0.0)..d_hi)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .x_desc("flow rate q")
        .y_desc("precompression δ")
        .figure_axes()
        .draw()
        .map_err(fig_err)?;
    if let Some(h) = hopf {
        let grey = RGBColor(120, 120, 120);
        chart
            .draw_series(LineSeries::new(
                h.points
                    .iter()
                    .map(|p| (value(p, "q"), value(p, "delta")))
                    .filter(|(q, d)| *q <= q_hi && *d >= d_lo && *d <= d_hi),
                grey.stroke_width(2),
            ))
            .map_err(fig_err)?
            .label("Hopf curve")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(2))
            });
    }
    let red = RGBColor(214, 39, 40);
    chart
        .draw_series(LineSeries::new(
            c.iter().map(|p| (p.p1, p.p2)),
            red.stroke_width(3),
        ))
        .map_err(fig_err)?
        .label(format!("{name} curve"))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(3)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(fig_err)?;
    root.present().map_err(fig_err)
}

/// Writes `curve.{png,svg}`: a two-parameter curve in (q, δ), with the Hopf curve when given.
pub fn curves(
    dir: &Path,
    name: &str,
    c: &[poppet::orbits::curves::CurvePoint],
    hopf: Option<&poppet::equilibria::hopf_curve::HopfCurve>,
) -> RenderResult<()> {
    register_font();
    if c.is_empty() {
        return Err(RenderError("figure: the curve is empty".into()));
    }
    png_and_svg!(dir, "curve", (1100, 800), draw_curves(name, c, hopf))
}
