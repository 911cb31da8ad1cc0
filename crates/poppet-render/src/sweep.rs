//! The brute-force one-parameter diagram: impact speeds (or lift maxima) per sweep direction.

use super::common::*;
use crate::RenderResult;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Writes `sweep.{png,svg}`: impact speeds (and maxima of the lift when there are no impacts)
/// against the swept parameter, one colour per sweep direction.
pub fn sweep(dir: &Path, param: &str, points: &[(f64, &'static str, f64)]) -> RenderResult<()> {
    register_font();
    png_and_svg!(dir, "sweep", (1200, 750), draw_sweep(param, points))
}

pub(super) fn draw_sweep<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    param: &str,
    points: &[(f64, &'static str, f64)],
) -> RenderResult<()> {
    root.fill(&WHITE).map_err(fig_err)?;
    let (x0, x1) = range(points.iter().map(|p| p.0));
    let (y0, y1) = range(points.iter().map(|p| p.2).chain([0.0]));
    let rows = ["up", "down", "fresh"]
        .iter()
        .filter(|d| points.iter().any(|p| p.1 == **d))
        .count();
    let (y0, y1) = headroom((y0, y1), rows, 14, root.dim_in_pixel().1 as f64 - 110.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "brute-force bifurcation diagram: impact speed |y2| at impact",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .x_desc(param)
        .y_desc("|y2| at impact")
        .figure_axes()
        .draw()
        .map_err(fig_err)?;
    for (dir, colour) in [
        ("up", RGBColor(31, 119, 180)),
        ("down", RGBColor(214, 39, 40)),
        ("fresh", RGBColor(40, 40, 40)),
    ] {
        let all: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.1 == dir)
            .map(|p| (p.0, p.2))
            .collect();
        let pts: Vec<(f64, f64)> = thin(&all, (x0, x1), (y0, y1)).collect();
        if pts.is_empty() {
            continue;
        }
        chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 1, colour.filled())))
            .map_err(fig_err)?
            .label(format!("sweep {dir}"))
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, colour.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(fig_err)?;
    root.present().map_err(fig_err)
}
