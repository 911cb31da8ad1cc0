//! The two-parameter map coloured by attractor class, with a legend of regimes.

use super::common::*;
use crate::RenderResult;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Colour of an attractor class in maps.
pub(super) fn class_colour(class: &str) -> RGBColor {
    let (r, g, b) = super::palette::class_rgb(class);
    RGBColor(r, g, b)
}

pub(super) fn draw_map<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    study: &poppet::valve::studies::MapStudy,
    cells: &poppet::valve::studies::MapClasses,
) -> RenderResult<()> {
    let g = &study.grid;
    let class_of = |i: usize| {
        cells
            .classes
            .get(cells.code[i] as usize)
            .map(|s| s.as_str())
    };
    let half = |a: &poppet::sweep::Axis| {
        if a.n > 1 {
            0.5 * (a.to - a.from).abs() / (a.n - 1) as f64
        } else {
            0.5
        }
    };
    let (hx, hy) = (half(&g.first), half(&g.second));
    let (x0, x1) = (
        g.first.from.min(g.first.to) - hx,
        g.first.from.max(g.first.to) + hx,
    );
    let (y0, y1) = (
        g.second.from.min(g.second.to) - hy,
        g.second.from.max(g.second.to) + hy,
    );
    root.fill(&WHITE).map_err(fig_err)?;
    let (plot, legend) = root.split_horizontally(root.dim_in_pixel().0 - 260);
    let mut chart = ChartBuilder::on(&plot)
        .caption("attractors of the relief valve", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(g.first.name.as_str())
        .y_desc(g.second.name.as_str())
        .figure_axes()
        .draw()
        .map_err(fig_err)?;
    chart
        .draw_series((0..g.len()).filter_map(|i| {
            let class = class_of(i)?;
            let (x, y) = g.point(i);
            Some(Rectangle::new(
                [(x - hx, y - hy), (x + hx, y + hy)],
                class_colour(class).filled(),
            ))
        }))
        .map_err(fig_err)?;
    if study.probe {
        chart
            .draw_series((0..g.len()).filter(|i| cells.coexists[*i]).map(|i| {
                let (x, y) = g.point(i);
                Cross::new((x, y), 3, BLACK.stroke_width(1))
            }))
            .map_err(fig_err)?;
    }
    let mut classes = cells.classes.clone();
    classes.sort_by_key(|c| super::palette::class_order(c));
    let mut y = 60;
    legend
        .draw(&Text::new("regimes", (10, 30), ("sans-serif", 17)))
        .map_err(fig_err)?;
    for c in &classes {
        legend
            .draw(&Rectangle::new(
                [(10, y), (30, y + 16)],
                class_colour(c).filled(),
            ))
            .map_err(fig_err)?;
        legend
            .draw(&Text::new(c.clone(), (38, y + 2), ("sans-serif", 14)))
            .map_err(fig_err)?;
        y += 24;
    }
    if study.probe {
        legend
            .draw(&Cross::new((20, y + 8), 4, BLACK.stroke_width(1)))
            .map_err(fig_err)?;
        legend
            .draw(&Text::new(
                "stable equilibrium",
                (38, y),
                ("sans-serif", 14),
            ))
            .map_err(fig_err)?;
        legend
            .draw(&Text::new(
                "coexists with oscillation",
                (38, y + 16),
                ("sans-serif", 14),
            ))
            .map_err(fig_err)?;
    }
    root.present().map_err(fig_err)
}

/// Writes `map.png` (and `map.svg` for grids up to 100 000 points): the grid coloured by
/// attractor class, with a legend of regimes.
pub fn map(
    dir: &Path,
    study: &poppet::valve::studies::MapStudy,
    cells: &poppet::valve::studies::MapClasses,
) -> RenderResult<()> {
    register_font();
    png_and_svg!(
        dir,
        "map",
        (1160, 800),
        svg if cells.code.len() <= 100_000,
        draw_map(study, cells)
    )
}
