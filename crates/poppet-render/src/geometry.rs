//! The geometry of chatter: pre-image curves of the grazing set over the basins of complete chatter.

use super::common::*;
use super::key;
use crate::RenderResult;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

pub(super) fn fate_colour(fate: &str, impacts: u64) -> RGBColor {
    // Complete chatter in blues, incomplete in oranges (lighter with more impacts).
    let shade = |base: (u8, u8, u8), k: u64| {
        let f = (k.min(12) as f64 / 12.0) * 0.6;
        let mix = |c: u8| (c as f64 + (255.0 - c as f64) * f) as u8;
        RGBColor(mix(base.0), mix(base.1), mix(base.2))
    };
    match fate {
        "complete" => shade((30, 90, 180), impacts),
        "incomplete" => shade((220, 110, 20), impacts),
        _ => RGBColor(235, 235, 235),
    }
}

pub(super) fn draw_geometry<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    basins: Option<(
        &poppet::sweep::Axis,
        &poppet::sweep::Axis,
        &[poppet::valve::geometry::basins::BasinCell],
    )>,
    pts: &[poppet::valve::geometry::preimages::PreimagePoint],
    lift_section: bool,
) -> RenderResult<()> {
    // The section's free coordinate: y2 just before impact, or y1 on y2 = 0.
    let c = if lift_section { 0 } else { 1 };
    root.fill(&WHITE).map_err(fig_err)?;
    let (x0, x1, y0, y1) = match basins {
        Some((ax, ay, _)) => (
            ax.from.min(ax.to),
            ax.from.max(ax.to),
            ay.from.min(ay.to),
            ay.from.max(ay.to),
        ),
        None => {
            let (a, b) = range(pts.iter().map(|p| p.y[c]).chain([0.0]));
            let (c, d) = range(pts.iter().map(|p| p.y[2]));
            (a, b, c, d)
        }
    };
    // The key goes beside the plot, never over the cells.
    let root = root.titled(title, ("sans-serif", 20)).map_err(fig_err)?;
    let (plot, side) = root.split_horizontally(root.dim_in_pixel().0 - 300);
    let mut keys = Vec::new();
    let mut chart = ChartBuilder::on(&plot)
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(if lift_section {
            "y1 at a maximum (y2 = 0)"
        } else {
            "y2 just before impact"
        })
        .y_desc(if lift_section { "y3" } else { "y3 at impact" })
        .figure_axes()
        .draw()
        .map_err(fig_err)?;
    if let Some((ax, ay, cells)) = basins {
        let hx = if ax.n > 1 {
            0.5 * (ax.to - ax.from).abs() / (ax.n - 1) as f64
        } else {
            0.5
        };
        let hy = if ay.n > 1 {
            0.5 * (ay.to - ay.from).abs() / (ay.n - 1) as f64
        } else {
            0.5
        };
        chart
            .draw_series(cells.iter().map(|c| {
                Rectangle::new(
                    [(c.y2 - hx, c.y3 - hy), (c.y2 + hx, c.y3 + hy)],
                    fate_colour(c.fate.name(), c.fate.impacts()).filled(),
                )
            }))
            .map_err(fig_err)?;
        keys.push(key::Group {
            title: "basins".into(),
            entries: vec![
                (
                    key::Swatch::Fill(fate_colour("complete", 0)),
                    "complete chatter (accumulates and sticks; lighter: more impacts)".into(),
                ),
                (
                    key::Swatch::Fill(fate_colour("incomplete", 0)),
                    "incomplete chatter (lighter: more impacts)".into(),
                ),
            ],
        });
    }
    let mut curves = Vec::new();
    let palette = [
        RGBColor(0, 0, 0),
        RGBColor(200, 0, 0),
        RGBColor(0, 140, 0),
        RGBColor(120, 0, 160),
        RGBColor(0, 120, 160),
        RGBColor(160, 100, 0),
    ];
    let kmax = pts.iter().map(|p| p.k).max().unwrap_or(0);
    for k in 1..=kmax {
        let colour = palette[(k - 1) % palette.len()];
        let mut first = true;
        let branches = pts
            .iter()
            .filter(|p| p.k == k)
            .map(|p| p.branch)
            .max()
            .unwrap_or(0);
        for b in 0..=branches {
            let line: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| p.k == k && p.branch == b)
                .map(|p| (p.y[c], p.y[2]))
                .filter(|(x, y)| *x >= x0 && *x <= x1 && *y >= y0 && *y <= y1)
                .collect();
            if line.len() < 2 {
                continue;
            }
            chart
                .draw_series(LineSeries::new(line, colour.stroke_width(2)))
                .map_err(fig_err)?;
            if first {
                curves.push((key::Swatch::Line(colour), format!("pre-image k = {k}")));
                first = false;
            }
        }
    }
    if !curves.is_empty() {
        keys.push(key::Group {
            title: "pre-images of the grazing set".into(),
            entries: curves,
        });
    }
    key::draw(&side, &keys)?;
    root.present().map_err(fig_err)
}

/// Writes `NAME.{png,svg}`: the basins (if given) with the pre-image curves over them.
pub fn geometry(
    dir: &Path,
    name: &str,
    valve: &poppet::valve::Valve,
    basins: Option<(
        &poppet::sweep::Axis,
        &poppet::sweep::Axis,
        &[poppet::valve::geometry::basins::BasinCell],
    )>,
    pts: &[poppet::valve::geometry::preimages::PreimagePoint],
    lift_section: bool,
) -> RenderResult<()> {
    register_font();
    let p = valve.p;
    let title = format!(
        "chatter geometry on the section {} (q = {}, δ = {}, r = {})",
        if lift_section {
            "y2 = 0"
        } else {
            "just before impact"
        },
        p.q,
        p.delta,
        p.r
    );
    png_and_svg!(
        dir,
        name,
        (1350, 850),
        draw_geometry(&title, basins, pts, lift_section)
    )
}
