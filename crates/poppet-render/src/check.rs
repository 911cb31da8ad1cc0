//! The designer's check: mean and peak pressure against flow for both sweeps, with the set
//! pressure, the overpressure limit, the rated flow and the margins; below it the regimes of
//! each sweep as coloured bands with their key.

use super::common::*;
use crate::RenderResult;
use plotters::coord::Shift;
use plotters::prelude::*;
use poppet::sweep::Direction;
use poppet::valve::studies::check::{Check, Regime};
use std::path::Path;

/// The colour of each regime (one palette for the check's figure and page).
pub fn regime_colour(r: Regime) -> RGBColor {
    match r {
        Regime::Closed => RGBColor(120, 120, 120),
        Regime::StableOpen => RGBColor(102, 189, 99),
        Regime::Pinned => RGBColor(26, 152, 80),
        Regime::Oscillating => RGBColor(116, 173, 209),
        Regime::Impacting => RGBColor(253, 174, 97),
        Regime::Chatter => RGBColor(215, 48, 39),
        Regime::Irregular => RGBColor(153, 112, 171),
        Regime::Failed => RGBColor(0, 0, 0),
    }
}

const REGIMES: [Regime; 8] = [
    Regime::Closed,
    Regime::StableOpen,
    Regime::Pinned,
    Regime::Oscillating,
    Regime::Impacting,
    Regime::Chatter,
    Regime::Irregular,
    Regime::Failed,
];

/// Writes `<stem>.{png,svg}` for one check.
pub fn check(dir: &Path, stem: &str, c: &Check) -> RenderResult<()> {
    register_font();
    png_and_svg!(dir, stem, (1200, 820), draw_check(c))
}

fn draw_check<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, c: &Check) -> RenderResult<()> {
    root.fill(&WHITE).map_err(fig_err)?;
    let (top, bottom) = root.split_vertically(560);
    let (x0, x1) = c.flow_range_lpm;
    let pad = 0.02 * (x1 - x0);
    let (x0, x1) = (x0 - pad, x1 + pad);
    let over = c.set_pressure_bar * (1.0 + c.study.thresholds.max_overpressure_percent / 100.0);
    let (y0, y1) = range(
        c.points
            .iter()
            .flat_map(|p| {
                [
                    p.mean_pressure_bar,
                    p.peak_pressure_bar,
                    p.transient_peak_pressure_bar,
                ]
            })
            .chain([c.set_pressure_bar, over]),
    );
    // Head room above the data for the key (upper left).
    let y1 = y1 + 0.6 * (y1 - y0);
    let name = c.name.as_deref().unwrap_or("valve");
    let title = match c.max_lift_mm {
        Some(l) => format!("{name}, lift stop {l:.3} mm: pressure against flow"),
        None => format!("{name}: pressure against flow"),
    };
    let mut chart = ChartBuilder::on(&top)
        .caption(title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .x_desc("pump flow (l/min)")
        .y_desc("chamber pressure (bar)")
        .figure_axes()
        .draw()
        .map_err(fig_err)?;
    let hline = |y: f64| vec![(x0, y), (x1, y)];
    let vline = |x: f64| vec![(x, y0), (x, y1)];
    chart
        .draw_series(LineSeries::new(
            hline(c.set_pressure_bar),
            BLACK.stroke_width(2),
        ))
        .map_err(fig_err)?
        .label(format!("set pressure {:.2} bar", c.set_pressure_bar))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(2)));
    let grey = RGBColor(150, 150, 150);
    chart
        .draw_series(LineSeries::new(hline(over), grey.stroke_width(2)))
        .map_err(fig_err)?
        .label(format!(
            "overpressure limit +{} %",
            c.study.thresholds.max_overpressure_percent
        ))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], grey.stroke_width(2)));
    let rated = RGBColor(60, 60, 60);
    chart
        .draw_series(LineSeries::new(
            vline(c.rated_flow_lpm),
            rated.stroke_width(1),
        ))
        .map_err(fig_err)?
        .label(format!("rated flow {:.2} l/min", c.rated_flow_lpm))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], rated.stroke_width(1)));
    let marks = [
        (
            c.hopf
                .map(|h| (h.flow_lpm, format!("Hopf ({})", h.kind.name()))),
            RGBColor(117, 52, 178),
        ),
        (
            c.grazing.map(|g| (g.flow_lpm, "grazing".to_string())),
            RGBColor(230, 120, 20),
        ),
        (
            c.pinned_from
                .map(|g| (g.flow_lpm, "pinned from".to_string())),
            RGBColor(26, 152, 80),
        ),
    ];
    for (m, colour) in marks {
        if let Some((x, label)) = m {
            chart
                .draw_series(LineSeries::new(vline(x), colour.stroke_width(2)))
                .map_err(fig_err)?
                .label(format!("{label} {x:.2} l/min"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
                });
        }
    }
    for (dir, colour) in [
        (Direction::Up, RGBColor(31, 119, 180)),
        (Direction::Down, RGBColor(214, 39, 40)),
    ] {
        let pts: Vec<(f64, f64)> = c
            .points
            .iter()
            .filter(|p| p.direction == dir && p.mean_pressure_bar.is_finite())
            .map(|p| (p.flow_lpm, p.mean_pressure_bar))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
            .map_err(fig_err)?
            .label(format!("mean pressure, flow {}", dir.name()))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 3, colour.filled())))
            .map_err(fig_err)?;
        chart
            .draw_series(
                c.points
                    .iter()
                    .filter(|p| {
                        p.direction == dir && p.regime.vibrates() && p.peak_pressure_bar.is_finite()
                    })
                    .map(|p| TriangleMarker::new((p.flow_lpm, p.peak_pressure_bar), 5, colour)),
            )
            .map_err(fig_err)?
            .label(format!("peak pressure of a vibration, flow {}", dir.name()))
            .legend(move |(x, y)| TriangleMarker::new((x + 8, y), 5, colour));
        // The transients between flows (judged with the peaks by the overpressure verdict).
        chart
            .draw_series(
                c.points
                    .iter()
                    .filter(|p| p.direction == dir && p.transient_peak_pressure_bar.is_finite())
                    .map(|p| Cross::new((p.flow_lpm, p.transient_peak_pressure_bar), 4, colour)),
            )
            .map_err(fig_err)?
            .label(format!("highest transient pressure, flow {}", dir.name()))
            .legend(move |(x, y)| Cross::new((x + 8, y), 4, colour));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(fig_err)?;
    // The regime bands: the rising sweep above, the falling one below.
    let mut bands = ChartBuilder::on(&bottom)
        .margin(14)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, 0.0..3.2)
        .map_err(fig_err)?;
    bands
        .configure_mesh()
        .disable_mesh()
        .y_labels(0)
        .x_desc("pump flow (l/min)")
        .figure_axes()
        .draw()
        .map_err(fig_err)?;
    for (dir, row) in [(Direction::Up, 2.0), (Direction::Down, 1.0)] {
        let pts: Vec<_> = c.points.iter().filter(|p| p.direction == dir).collect();
        for (i, p) in pts.iter().enumerate() {
            let left = if i == 0 {
                p.flow_lpm
            } else {
                0.5 * (pts[i - 1].flow_lpm + p.flow_lpm)
            };
            let right = if i + 1 == pts.len() {
                p.flow_lpm
            } else {
                0.5 * (p.flow_lpm + pts[i + 1].flow_lpm)
            };
            bands
                .draw_series(std::iter::once(Rectangle::new(
                    [(left, row - 0.9), (right, row - 0.1)],
                    regime_colour(p.regime).filled(),
                )))
                .map_err(fig_err)?;
        }
        // The row's name in the label area, left of the plot.
        let (px, py) = bands.backend_coord(&(x0, row - 0.5));
        let (bx, by) = bottom.get_base_pixel();
        bottom
            .draw_text(
                &format!("flow {}", dir.name()),
                &("sans-serif", 14).into_font().into_text_style(&bottom),
                (px - bx - 64, py - by - 7),
            )
            .map_err(fig_err)?;
    }
    // The key: every regime, in a fixed order, on the top row.
    let step = (x1 - x0) / REGIMES.len() as f64;
    for (i, r) in REGIMES.iter().enumerate() {
        let x = x0 + step * i as f64;
        bands
            .draw_series(std::iter::once(Rectangle::new(
                [(x, 2.3), (x + 0.12 * step, 3.0)],
                regime_colour(*r).filled(),
            )))
            .map_err(fig_err)?;
        bands
            .draw_series(std::iter::once(Text::new(
                r.name().to_string(),
                (x + 0.15 * step, 2.85),
                ("sans-serif", 14).into_font(),
            )))
            .map_err(fig_err)?;
    }
    root.present().map_err(fig_err)
}
