//! The stability chart: regions from the map with the bifurcation curves on top.

use super::common::*;
use super::key;
use crate::RenderResult;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

pub(super) fn draw_chart<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    study: &poppet::valve::studies::MapStudy,
    cells: &poppet::valve::studies::MapClasses,
    curves: &[poppet::valve::studies::chart::ChartCurve],
    (q0, q1): (f64, f64),
    (d0, d1): (f64, f64),
) -> RenderResult<()> {
    let g = &study.grid;
    root.fill(&WHITE).map_err(fig_err)?;
    let (plot, legend) = root.split_horizontally(root.dim_in_pixel().0 - 330);
    let mut chart = ChartBuilder::on(&plot)
        .caption("stability chart of the relief valve", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(q0..q1, d0..d1)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("flow rate q")
        .y_desc("precompression δ")
        .figure_axes()
        .draw()
        .map_err(fig_err)?;
    let half = |a: &poppet::sweep::Axis| {
        if a.n > 1 {
            0.5 * (a.to - a.from).abs() / (a.n - 1) as f64
        } else {
            0.5
        }
    };
    let (hx, hy) = (half(&g.first), half(&g.second));
    // Regions: the map's classes grouped into the designer's regimes.
    let regime = |class: &str, coexists: bool| -> (&'static str, RGBColor) {
        if coexists {
            return (
                "coexistence: stable valve and large oscillation",
                RGBColor(250, 200, 90),
            );
        }
        match class {
            "equilibrium" => ("stable valve", RGBColor(200, 235, 200)),
            "periodic" => ("non-impacting oscillation", RGBColor(170, 200, 240)),
            "chatter-sticking" => ("chatter with sticking", RGBColor(150, 150, 150)),
            "pinned" => ("pinned on the upper stop", RGBColor(120, 200, 160)),
            c if c.starts_with("impacting-stop") => {
                ("bouncing on the upper stop", RGBColor(240, 200, 150))
            }
            c if c.starts_with("impacting-periodic") => {
                ("impacting oscillation", RGBColor(245, 160, 120))
            }
            _ => ("irregular impacting motion", RGBColor(225, 140, 200)),
        }
    };
    let mut centroids: std::collections::BTreeMap<&'static str, (f64, f64, usize, RGBColor)> =
        Default::default();
    chart
        .draw_series((0..g.len()).filter_map(|i| {
            let class = cells.classes.get(cells.code[i] as usize)?;
            let (x, y) = g.point(i);
            let (name, colour) = regime(class, cells.coexists[i]);
            let e = centroids.entry(name).or_insert((0.0, 0.0, 0, colour));
            e.0 += x;
            e.1 += y;
            e.2 += 1;
            Some(Rectangle::new(
                [(x - hx, y - hy), (x + hx, y + hy)],
                colour.filled(),
            ))
        }))
        .map_err(fig_err)?;
    let mut curve_keys: Vec<(key::Swatch, String)> = Vec::new();
    // Special points: one dot each; points closer than 20 px share one text.
    let mut specials: Vec<((f64, f64), String)> = Vec::new();
    for c in curves {
        let (name, pts, special) = (c.kind.name(), &c.points, &c.special);
        let Some(((r, g, b), dashed, label)) = super::palette::curve_style(name) else {
            continue;
        };
        let colour = RGBColor(r, g, b);
        let inside: Vec<(f64, f64)> = pts
            .iter()
            .copied()
            .filter(|(q, d)| *q >= q0 && *q <= q1 && *d >= d0 && *d <= d1)
            .collect();
        if inside.len() < 2 {
            continue;
        }
        if dashed {
            chart
                .draw_series(DashedLineSeries::new(inside, 10, 6, colour.stroke_width(3)))
                .map_err(fig_err)?;
        } else {
            chart
                .draw_series(LineSeries::new(inside, colour.stroke_width(3)))
                .map_err(fig_err)?;
        }
        if !curve_keys.iter().any(|(_, l)| l == label) {
            let swatch = if dashed {
                key::Swatch::Dashed(colour)
            } else {
                key::Swatch::Line(colour)
            };
            curve_keys.push((swatch, label.to_string()));
        }
        for sp in special {
            let (q, d) = (sp.q, sp.delta);
            if q >= q0 && q <= q1 && d >= d0 && d <= d1 {
                let px = chart.backend_coord(&(q, d));
                let near = specials.iter_mut().find(|(p, _)| {
                    let o = chart.backend_coord(p);
                    (o.0 - px.0).abs() + (o.1 - px.1).abs() < 20
                });
                match near {
                    Some((_, text)) if !text.contains(sp.kind.name()) => {
                        text.push_str(" / ");
                        text.push_str(sp.kind.name());
                    }
                    Some(_) => {}
                    None => specials.push(((q, d), sp.kind.name().to_string())),
                }
            }
        }
    }
    for ((q, d), text) in &specials {
        chart
            .draw_series([EmptyElement::at((*q, *d))
                + Circle::new((0, 0), 6, BLACK.filled())
                + Text::new(text.clone(), (10, 4), ("sans-serif", 15))])
            .map_err(fig_err)?;
    }
    let regions = centroids
        .iter()
        .map(|(name, (_, _, n, colour))| {
            (key::Swatch::Fill(*colour), format!("{name} ({n} cells)"))
        })
        .collect();
    key::draw(
        &legend,
        &[
            key::Group {
                title: "curves".into(),
                entries: curve_keys,
            },
            key::Group {
                title: "regions (brute force)".into(),
                entries: regions,
            },
        ],
    )?;
    root.present().map_err(fig_err)
}

/// Writes `chart.{png,svg}`: regions from the map with the bifurcation curves on top.
pub fn chart(
    dir: &Path,
    study: &poppet::valve::studies::MapStudy,
    cells: &poppet::valve::studies::MapClasses,
    curves: &[poppet::valve::studies::chart::ChartCurve],
    q: (f64, f64),
    d: (f64, f64),
) -> RenderResult<()> {
    register_font();
    png_and_svg!(
        dir,
        "chart",
        (1300, 850),
        svg if cells.code.len() <= 100_000,
        draw_chart(study, cells, curves, q, d)
    )
}
