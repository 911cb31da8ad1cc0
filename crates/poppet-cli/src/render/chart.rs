//! The stability chart: regions from the map with the bifurcation curves on top.

use super::common::*;
use crate::error::CliResult;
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
) -> CliResult<()> {
    let g = &study.grid;
    root.fill(&WHITE).map_err(fig_err)?;
    let (plot, legend) = root.split_horizontally(root.dim_in_pixel().0 - 280);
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
        .label_style(("sans-serif", 15))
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
    let styles: [(&str, RGBColor, bool); 7] = [
        ("hopf-supercritical", RGBColor(20, 60, 160), false),
        ("hopf-subcritical", RGBColor(20, 60, 160), true),
        ("grazing", RGBColor(200, 0, 0), false),
        ("period-doubling", RGBColor(0, 120, 0), false),
        ("fold", RGBColor(150, 60, 0), true),
        ("sticking-onset", RGBColor(90, 0, 120), false),
        ("pinned-border", RGBColor(0, 110, 60), true),
    ];
    let mut labelled = std::collections::BTreeSet::new();
    for c in curves {
        let (name, pts, special) = (c.kind.name(), &c.points, &c.special);
        let Some((_, colour, dashed)) = styles.iter().find(|s| s.0 == name) else {
            continue;
        };
        let colour = *colour;
        let inside: Vec<(f64, f64)> = pts
            .iter()
            .copied()
            .filter(|(q, d)| *q >= q0 && *q <= q1 && *d >= d0 && *d <= d1)
            .collect();
        if inside.len() < 2 {
            continue;
        }
        let label = match name {
            "hopf-supercritical" => "Hopf, supercritical",
            "hopf-subcritical" => "Hopf, subcritical",
            "grazing" => "grazing of the Hopf cycle",
            "fold" => "fold of cycles (from the Bautin point)",
            "sticking-onset" => "end of sticking (located points)",
            "pinned-border" => "pinned on the upper stop above this flow",
            _ => "period doubling (period-1 impacting)",
        };
        let s = if *dashed {
            chart
                .draw_series(DashedLineSeries::new(inside, 10, 6, colour.stroke_width(3)))
                .map_err(fig_err)?
        } else {
            chart
                .draw_series(LineSeries::new(inside, colour.stroke_width(3)))
                .map_err(fig_err)?
        };
        if labelled.insert(label) {
            s.label(label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
            });
        }
        for sp in special {
            let (q, d) = (sp.q, sp.delta);
            if q >= q0 && q <= q1 && d >= d0 && d <= d1 {
                chart
                    .draw_series([EmptyElement::at((q, d))
                        + Circle::new((0, 0), 6, BLACK.filled())
                        + Text::new(sp.kind.name(), (8, -14), ("sans-serif", 14))])
                    .map_err(fig_err)?;
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(fig_err)?;
    legend
        .draw(&Text::new(
            "regions (brute force)",
            (10, 30),
            ("sans-serif", 17),
        ))
        .map_err(fig_err)?;
    let mut yy = 60;
    for (name, (_, _, n, colour)) in &centroids {
        legend
            .draw(&Rectangle::new([(10, yy), (30, yy + 16)], colour.filled()))
            .map_err(fig_err)?;
        legend
            .draw(&Text::new(
                format!("{name} ({n})"),
                (38, yy + 2),
                ("sans-serif", 13),
            ))
            .map_err(fig_err)?;
        yy += 24;
    }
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
) -> CliResult<()> {
    register_font();
    png_and_svg!(
        dir,
        "chart",
        (1300, 850),
        svg if cells.code.len() <= 100_000,
        draw_chart(study, cells, curves, q, d)
    )
}
