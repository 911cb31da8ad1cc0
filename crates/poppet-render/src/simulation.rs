//! The time series with events marked, and phase portraits with the seat.

use super::common::*;
use crate::{Bands, RenderError, RenderResult};
use plotters::coord::Shift;
use plotters::prelude::*;
use poppet::sim::EventKind;
use std::path::Path;

pub(super) fn time_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    samples: &Samples,
    events: &Events,
    bands: &Bands,
    comp: usize,
    name: &str,
    caption: Option<&str>,
) -> RenderResult<()> {
    let (t0, t1) = range(samples.iter().map(|s| s.0));
    let (lo, hi) = range(samples.iter().map(|s| s.1[comp]));
    let kinds = [
        EventKind::Impact,
        EventKind::Graze,
        EventKind::Chatter,
        EventKind::Stick,
        EventKind::Release,
    ];
    let rows = 1 + kinds
        .iter()
        .filter(|k| events.iter().any(|e| e.0 == **k))
        .count();
    let plot_px = area.dim_in_pixel().1 as f64 - if caption.is_some() { 100.0 } else { 70.0 };
    let (lo, hi) = headroom((lo, hi), rows, 14, plot_px);
    let mut b = ChartBuilder::on(area);
    if let Some(c) = caption {
        b.caption(c, ("sans-serif", 20));
    }
    let mut chart = b
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, lo..hi)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .x_desc("t")
        .y_desc(name)
        .figure_axes()
        .draw()
        .map_err(fig_err)?;
    chart
        .draw_series(LineSeries::new(
            samples.iter().map(|s| (s.0, s.1[comp])),
            RGBColor(31, 119, 180).stroke_width(1),
        ))
        .map_err(fig_err)?
        .label(name)
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RGBColor(31, 119, 180)));
    // Sticking and chatter as bands along the foot of the panel, at least two pixels wide
    // so that they show at any time span.
    let plot_w = (area.dim_in_pixel().0 as f64 - 94.0).max(1.0);
    let min_w = 2.0 * (t1 - t0) / plot_w;
    let foot = (lo, lo + 0.04 * (hi - lo));
    for (list, color, label) in [
        (&bands.sticking, RGBColor(150, 150, 150), "sticking"),
        (&bands.chatter, RGBColor(255, 159, 28), "chatter sequence"),
    ] {
        if list.is_empty() {
            continue;
        }
        chart
            .draw_series(list.iter().map(|&(a, b)| {
                let b = b.max(a + min_w);
                Rectangle::new([(a, foot.0), (b, foot.1)], color.filled())
            }))
            .map_err(fig_err)?
            .label(label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 4), (x + 16, y + 4)], color.filled()));
    }
    for kind in kinds {
        let Some((color, label)) = marker(kind) else {
            continue;
        };
        let pts: Vec<(f64, f64)> = events
            .iter()
            .filter(|e| e.0 == kind)
            .map(|e| (e.1, e.2[comp]))
            .collect();
        if pts.is_empty() {
            continue;
        }
        chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled())))
            .map_err(fig_err)?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 8, y), 3, color.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(fig_err)?;
    Ok(())
}

pub(super) fn phase_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    samples: &Samples,
    events: &Events,
    comp: usize,
    name: &str,
) -> RenderResult<()> {
    let (x_lo, x_hi) = range(samples.iter().map(|s| s.1[0]).chain([0.0]));
    let (lo, hi) = range(samples.iter().map(|s| s.1[comp]));
    let rows = 1 + usize::from(events.iter().any(|e| e.0 == EventKind::Impact));
    let (lo, hi) = headroom((lo, hi), rows, 14, area.dim_in_pixel().1 as f64 - 70.0);
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x_lo..x_hi, lo..hi)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .x_desc("y1 (lift)")
        .y_desc(name)
        .figure_axes()
        .draw()
        .map_err(fig_err)?;
    chart
        .draw_series(LineSeries::new(
            [(0.0, lo), (0.0, hi)],
            BLACK.stroke_width(3),
        ))
        .map_err(fig_err)?
        .label("seat y1 = 0")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(3)));
    chart
        .draw_series(LineSeries::new(
            samples.iter().map(|s| (s.1[0], s.1[comp])),
            RGBColor(31, 119, 180).stroke_width(1),
        ))
        .map_err(fig_err)?;
    let imp: Vec<(f64, f64)> = events
        .iter()
        .filter(|e| e.0 == EventKind::Impact)
        .map(|e| (e.2[0], e.2[comp]))
        .collect();
    if !imp.is_empty() {
        let c = RGBColor(214, 39, 40);
        chart
            .draw_series(imp.into_iter().map(|p| Circle::new(p, 3, c.filled())))
            .map_err(fig_err)?
            .label("impact (before law)")
            .legend(move |(x, y)| Circle::new((x + 8, y), 3, c.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(fig_err)?;
    Ok(())
}

pub(super) fn draw_time<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    samples: &Samples,
    events: &Events,
    bands: &Bands,
) -> RenderResult<()> {
    root.fill(&WHITE).map_err(fig_err)?;
    let panels = root.split_evenly((2, 1));
    time_panel(
        &panels[0],
        samples,
        events,
        bands,
        0,
        "y1 (lift)",
        Some(title),
    )?;
    time_panel(&panels[1], samples, events, bands, 2, "y3 (pressure)", None)?;
    root.present().map_err(fig_err)
}

pub(super) fn draw_phase<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    samples: &Samples,
    events: &Events,
) -> RenderResult<()> {
    root.fill(&WHITE).map_err(fig_err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(fig_err)?;
    let panels = root.split_evenly((1, 2));
    phase_panel(&panels[0], samples, events, 1, "y2 (velocity)")?;
    phase_panel(&panels[1], samples, events, 2, "y3 (pressure)")?;
    root.present().map_err(fig_err)
}

/// Writes `timeseries.{png,svg}` (with the sticking and chatter `bands`) and
/// `phase.{png,svg}` into `dir`.
pub fn simulation(
    dir: &Path,
    title: &str,
    samples: &Samples,
    events: &Events,
    bands: &Bands,
) -> RenderResult<()> {
    register_font();
    if samples.is_empty() {
        return Err(RenderError("figure: no samples to draw".into()));
    }
    png_and_svg!(
        dir,
        "timeseries",
        (1200, 800),
        draw_time(title, samples, events, bands)
    )?;
    png_and_svg!(
        dir,
        "phase",
        (1400, 650),
        draw_phase(title, samples, events)
    )
}
