//! The report's one-parameter bifurcation diagram: continuation branches (stable solid,
//! unstable dashed) drawn over the brute-force cloud, in two panels: the lift maxima with the
//! equilibrium and the smooth cycle, and the impact speeds with the impacting orbits.

use crate::common::{fig_err, headroom, png_and_svg, range, register_font, thin, FigureAxes};
use crate::RenderResult;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// A branch to draw: points (parameter, value, stable).
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// Points in order along the branch.
    pub points: Vec<(f64, f64, bool)>,
    /// Colour.
    pub colour: RGBColor,
}

/// A labelled special point.
pub struct Mark {
    /// Parameter value.
    pub x: f64,
    /// Plotted value.
    pub y: f64,
    /// Text.
    pub label: String,
    /// 0: top panel, 1: bottom panel.
    pub panel: usize,
}

/// Everything the diagram shows.
pub struct Diagram<'a> {
    /// Parameter name for the x axis.
    pub param: &'a str,
    /// Brute-force lift maxima (parameter, y1).
    pub cloud_max: &'a [(f64, f64)],
    /// Brute-force impact speeds (parameter, |y2|).
    pub cloud_impact: &'a [(f64, f64)],
    /// Branches of the top panel.
    pub top: &'a [Curve],
    /// Branches of the bottom panel.
    pub bottom: &'a [Curve],
    /// Special points.
    pub marks: &'a [Mark],
    /// Captions of the two panels.
    pub captions: [&'a str; 2],
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    d: &Diagram,
    which: usize,
    x: (f64, f64),
) -> RenderResult<()> {
    let (cloud, curves, caption, ydesc) = if which == 0 {
        (d.cloud_max, d.top, d.captions[0], "y1")
    } else {
        (d.cloud_impact, d.bottom, d.captions[1], "|y2| at impact")
    };
    let (_, y1) = range(
        cloud
            .iter()
            .map(|p| p.1)
            .chain(curves.iter().flat_map(|c| c.points.iter().map(|p| p.1)))
            .chain([0.0]),
    );
    // Room above the data for the legend (cloud and branches), and for the labels of marks.
    let rows = usize::from(!cloud.is_empty()) + curves.len();
    let plot_px = area.dim_in_pixel().1 as f64 - 100.0;
    let (_, y1) = headroom((0.0, y1), rows, 14, plot_px);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x.0..x.1, 0.0..y1)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .x_desc(d.param)
        .y_desc(ydesc)
        .figure_axes()
        .draw()
        .map_err(fig_err)?;
    // The cloud first, the branches over it.
    let grey = RGBColor(150, 150, 150);
    if !cloud.is_empty() {
        chart
            .draw_series(thin(cloud, x, (0.0, y1)).map(|p| Circle::new(p, 1, grey.filled())))
            .map_err(fig_err)?
            .label("brute force (up and down sweeps)")
            .legend(move |(x, y)| Circle::new((x + 8, y), 3, grey.filled()));
    }
    for c in curves {
        let col = c.colour;
        let mut labelled = false;
        let mut start = 0;
        while start < c.points.len() {
            let stable = c.points[start].2;
            let mut end = start + 1;
            while end < c.points.len() && c.points[end].2 == stable {
                end += 1;
            }
            // Each run shares its last point with the next so the line has no gap.
            let pts: Vec<(f64, f64)> = c.points[start..(end + 1).min(c.points.len())]
                .iter()
                .map(|p| (p.0, p.1))
                .collect();
            if pts.len() >= 2 {
                let s = if stable {
                    chart
                        .draw_series(LineSeries::new(pts, col.stroke_width(3)))
                        .map_err(fig_err)?
                } else {
                    chart
                        .draw_series(DashedLineSeries::new(pts, 7, 5, col.stroke_width(2)))
                        .map_err(fig_err)?
                };
                if !labelled {
                    s.label(format!("{} (solid stable, dashed unstable)", c.label))
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(3))
                        });
                    labelled = true;
                }
            }
            start = end;
        }
    }
    for m in d.marks.iter().filter(|m| m.panel == which) {
        chart
            .draw_series([EmptyElement::at((m.x, m.y))
                + TriangleMarker::new((0, 0), 6, BLACK.filled())
                + Text::new(m.label.clone(), (6, -16), ("sans-serif", 13))])
            .map_err(fig_err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(fig_err)?;
    Ok(())
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, d: &Diagram) -> RenderResult<()> {
    root.fill(&WHITE).map_err(fig_err)?;
    let x = range(
        d.cloud_max.iter().chain(d.cloud_impact).map(|p| p.0).chain(
            d.top
                .iter()
                .chain(d.bottom)
                .flat_map(|c| c.points.iter().map(|p| p.0)),
        ),
    );
    let areas = root.split_evenly((2, 1));
    for (i, a) in areas.iter().enumerate() {
        panel(a, d, i, x)?;
    }
    root.present().map_err(fig_err)
}

/// Writes `<stem>.{png,svg}` into `dir`.
pub fn write(dir: &Path, stem: &str, d: &Diagram) -> RenderResult<()> {
    register_font();
    png_and_svg!(dir, stem, (1200, 1100), draw(d))
}
