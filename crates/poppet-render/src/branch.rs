//! A one-parameter orbit branch with stability and special points, over the equilibrium branch.

use super::common::*;
use crate::{RenderError, RenderResult};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

pub(super) fn draw_branch<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    param: &str,
    branch: &[poppet::orbits::OrbitPoint],
    eq: Option<&poppet::cont::Branch>,
) -> RenderResult<()> {
    root.fill(&WHITE).map_err(fig_err)?;
    let (x0, x1) = range(branch.iter().map(|p| p.param));
    let eq_pts: Vec<(f64, f64, Option<poppet::cont::Special>)> = eq
        .map(|b| {
            b.points
                .iter()
                .filter(|p| p.x[3] >= x0 && p.x[3] <= x1)
                .map(|p| (p.x[3], p.x[0], p.label))
                .collect()
        })
        .unwrap_or_default();
    // Labels go above their marker (clear of the tick labels under the axis), to its left
    // near the right edge.
    let offset = |x: f64| {
        if x > x0 + 0.7 * (x1 - x0) {
            (-190, -22)
        } else {
            (8, -16)
        }
    };
    let impacting = branch
        .first()
        .map(|p| p.max_position == f64::NEG_INFINITY || p.max_position == 0.0)
        .unwrap_or(false);
    // An impacting orbit's impact speed and the equilibrium's lift are different quantities:
    // the equilibrium then gets a panel of its own below, on the same q axis.
    let (top, bottom) = if impacting && !eq_pts.is_empty() {
        let h = root.dim_in_pixel().1;
        let (a, b) = root.split_vertically(h * 7 / 10);
        (a, Some(b))
    } else {
        (root.clone(), None)
    };
    let eq_here: &[(f64, f64, Option<poppet::cont::Special>)] =
        if bottom.is_some() { &[] } else { &eq_pts };
    let (_, y1) = range(
        branch
            .iter()
            .map(|p| p.amplitude)
            .chain(eq_here.iter().map(|p| p.1))
            .chain([0.0]),
    );
    let rows = 1
        + usize::from(branch.iter().any(|p| p.stable) && branch.iter().any(|p| !p.stable))
        + usize::from(!eq_here.is_empty());
    let (_, y1) = headroom((0.0, y1), rows, 14, top.dim_in_pixel().1 as f64 - 110.0);
    let mut chart = ChartBuilder::on(&top)
        .caption(
            if impacting {
                "one-parameter bifurcation diagram: impact speed of the orbit"
            } else {
                "one-parameter bifurcation diagram: maximum lift of the orbit"
            },
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, 0.0..y1)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .x_desc(param)
        .y_desc(if impacting {
            "|y2| at impact"
        } else {
            "max y1 (lift)"
        })
        .figure_axes()
        .draw()
        .map_err(fig_err)?;
    let blue = RGBColor(31, 119, 180);
    // Runs of equal stability: solid stable, dashed unstable.
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut stable = branch.first().map(|p| p.stable).unwrap_or(true);
    let (mut said_s, mut said_u) = (false, false);
    let mut flush =
        |chart: &mut ChartContext<DB, _>, run: &[(f64, f64)], stable: bool| -> RenderResult<()> {
            if run.len() < 2 {
                return Ok(());
            }
            if stable {
                let s = chart
                    .draw_series(LineSeries::new(run.to_vec(), blue.stroke_width(3)))
                    .map_err(fig_err)?;
                if !said_s {
                    s.label("stable orbit").legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(3))
                    });
                    said_s = true;
                }
            } else {
                let s = chart
                    .draw_series(DashedLineSeries::new(
                        run.to_vec(),
                        8,
                        5,
                        blue.stroke_width(2),
                    ))
                    .map_err(fig_err)?;
                if !said_u {
                    s.label("unstable orbit").legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(1))
                    });
                    said_u = true;
                }
            }
            Ok(())
        };
    for p in branch {
        if p.stable != stable {
            run.push((p.param, p.amplitude));
            flush(&mut chart, &run, stable)?;
            run = vec![(p.param, p.amplitude)];
            stable = p.stable;
        } else {
            run.push((p.param, p.amplitude));
        }
    }
    flush(&mut chart, &run, stable)?;
    if !eq_here.is_empty() {
        equilibrium_curve(&mut chart, eq_here, param, &offset)?;
    }
    for p in branch.iter().filter(|p| p.label.is_some()) {
        let l = p.label.map(|l| l.to_string()).unwrap_or_default();
        chart
            .draw_series([EmptyElement::at((p.param, p.amplitude))
                + TriangleMarker::new((0, 0), 7, RGBColor(214, 39, 40).filled())
                + Text::new(
                    format!("{l} ({param} = {:.4})", p.param),
                    offset(p.param),
                    ("sans-serif", 14),
                )])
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
    if let Some(area) = bottom {
        let (_, e1) = range(eq_pts.iter().map(|p| p.1).chain([0.0]));
        let mut eq_chart = ChartBuilder::on(&area)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, 0.0..e1)
            .map_err(fig_err)?;
        eq_chart
            .configure_mesh()
            .x_desc(param)
            .y_desc("equilibrium y1")
            .figure_axes()
            .draw()
            .map_err(fig_err)?;
        equilibrium_curve(&mut eq_chart, &eq_pts, param, &offset)?;
    }
    root.present().map_err(fig_err)
}

/// The equilibrium branch (its lift y1) with its Hopf points.
fn equilibrium_curve<DB: DrawingBackend>(
    chart: &mut ChartContext<
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    eq_pts: &[(f64, f64, Option<poppet::cont::Special>)],
    param: &str,
    offset: &dyn Fn(f64) -> (i32, i32),
) -> RenderResult<()> {
    let grey = RGBColor(90, 90, 90);
    chart
        .draw_series(LineSeries::new(
            eq_pts.iter().map(|p| (p.0, p.1)),
            grey.stroke_width(2),
        ))
        .map_err(fig_err)?
        .label("equilibrium y1")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(2)));
    for p in eq_pts
        .iter()
        .filter(|p| p.2 == Some(poppet::cont::Special::Hopf))
    {
        chart
            .draw_series([EmptyElement::at((p.0, p.1))
                + Circle::new((0, 0), 6, BLACK.filled())
                + Text::new(
                    format!("Hopf {param} = {:.4}", p.0),
                    offset(p.0),
                    ("sans-serif", 14),
                )])
            .map_err(fig_err)?;
    }
    Ok(())
}

/// Writes `branch.{png,svg}`: the orbit branch (maximum lift) with stability and special
/// points, and the equilibrium branch with its Hopf point when given.
pub fn branch_diagram(
    dir: &Path,
    param: &str,
    branch: &[poppet::orbits::OrbitPoint],
    eq: Option<&poppet::cont::Branch>,
) -> RenderResult<()> {
    register_font();
    if branch.is_empty() {
        return Err(RenderError("figure: the branch is empty".into()));
    }
    png_and_svg!(dir, "branch", (1200, 800), draw_branch(param, branch, eq))
}
