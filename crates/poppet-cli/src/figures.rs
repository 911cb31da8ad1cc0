//! Figures made from run results (PNG and SVG), with an embedded font so that no system font
//! library is needed: the time series with events marked, and phase portraits with the seat.

use crate::error::{CliError, CliResult};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

pub(crate) fn fig_err<E: std::fmt::Display>(e: E) -> CliError {
    CliError(format!("figure: {e}"))
}

/// Padded range of values (never empty).
pub fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

/// Marker style of an event kind.
/// The points of `cloud` with at most one per pixel of a 1200 × 500 plot (the figure looks the
/// same; the SVG stays small).
pub fn thin(
    cloud: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
) -> impl Iterator<Item = (f64, f64)> + '_ {
    let mut seen = std::collections::HashSet::new();
    let (sx, sy) = (
        1200.0 / (x.1 - x.0).max(1e-300),
        500.0 / (y.1 - y.0).max(1e-300),
    );
    cloud
        .iter()
        .copied()
        .filter(move |p| seen.insert((((p.0 - x.0) * sx) as i64, ((p.1 - y.0) * sy) as i64)))
}

fn marker(kind: &str) -> Option<(RGBColor, &'static str)> {
    match kind {
        "impact" => Some((RGBColor(214, 39, 40), "impact")),
        "graze" => Some((RGBColor(148, 103, 189), "graze")),
        "chatter" => Some((RGBColor(255, 127, 14), "chatter end")),
        "stick" => Some((RGBColor(44, 160, 44), "stick")),
        "release" => Some((RGBColor(23, 190, 207), "release")),
        _ => None,
    }
}

type Samples = [(f64, [f64; 3])];
type Events = [(&'static str, f64, [f64; 3])];

fn time_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    samples: &Samples,
    events: &Events,
    comp: usize,
    name: &str,
    caption: Option<&str>,
) -> CliResult<()> {
    let (t0, t1) = range(samples.iter().map(|s| s.0));
    let (lo, hi) = range(samples.iter().map(|s| s.1[comp]));
    let mut b = ChartBuilder::on(area);
    if let Some(c) = caption {
        b.caption(c, ("sans-serif", 20));
    }
    let mut chart = b
        .margin(12)
        .x_label_area_size(38)
        .y_label_area_size(62)
        .build_cartesian_2d(t0..t1, lo..hi)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .x_desc("t")
        .y_desc(name)
        .label_style(("sans-serif", 14))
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
    for kind in ["impact", "graze", "chatter", "stick", "release"] {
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
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(fig_err)?;
    Ok(())
}

fn phase_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    samples: &Samples,
    events: &Events,
    comp: usize,
    name: &str,
) -> CliResult<()> {
    let (x_lo, x_hi) = range(samples.iter().map(|s| s.1[0]).chain([0.0]));
    let (lo, hi) = range(samples.iter().map(|s| s.1[comp]));
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(38)
        .y_label_area_size(62)
        .build_cartesian_2d(x_lo..x_hi, lo..hi)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .x_desc("y1 (lift)")
        .y_desc(name)
        .label_style(("sans-serif", 14))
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
        .filter(|e| e.0 == "impact")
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
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(fig_err)?;
    Ok(())
}

fn draw_time<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    samples: &Samples,
    events: &Events,
) -> CliResult<()> {
    root.fill(&WHITE).map_err(fig_err)?;
    let panels = root.split_evenly((2, 1));
    time_panel(&panels[0], samples, events, 0, "y1 (lift)", Some(title))?;
    time_panel(&panels[1], samples, events, 2, "y3 (pressure)", None)?;
    root.present().map_err(fig_err)
}

fn draw_phase<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    samples: &Samples,
    events: &Events,
) -> CliResult<()> {
    root.fill(&WHITE).map_err(fig_err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(fig_err)?;
    let panels = root.split_evenly((1, 2));
    phase_panel(&panels[0], samples, events, 1, "y2 (velocity)")?;
    phase_panel(&panels[1], samples, events, 2, "y3 (pressure)")?;
    root.present().map_err(fig_err)
}

/// Writes `timeseries.{png,svg}` and `phase.{png,svg}` into `dir`.
pub fn simulation(dir: &Path, title: &str, samples: &Samples, events: &Events) -> CliResult<()> {
    register_font();
    if samples.is_empty() {
        return Err(CliError("figure: no samples to draw".into()));
    }
    let png = dir.join("timeseries.png");
    draw_time(
        BitMapBackend::new(&png, (1200, 800)).into_drawing_area(),
        title,
        samples,
        events,
    )?;
    let svg = dir.join("timeseries.svg");
    draw_time(
        SVGBackend::new(&svg, (1200, 800)).into_drawing_area(),
        title,
        samples,
        events,
    )?;
    let png = dir.join("phase.png");
    draw_phase(
        BitMapBackend::new(&png, (1400, 650)).into_drawing_area(),
        title,
        samples,
        events,
    )?;
    let svg = dir.join("phase.svg");
    draw_phase(
        SVGBackend::new(&svg, (1400, 650)).into_drawing_area(),
        title,
        samples,
        events,
    )?;
    Ok(())
}

fn draw_hopf<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    curve: &poppet::equilibria::hopf_curve::HopfCurve,
) -> CliResult<()> {
    use poppet::equilibria::hopf::{HopfKind, HopfPoint};
    let value = |p: &HopfPoint, n: &str| {
        p.parameters
            .iter()
            .find(|(k, _)| k == n)
            .map(|v| v.1)
            .unwrap_or(f64::NAN)
    };
    let qd = |p: &HopfPoint| (value(p, "q"), value(p, "delta"));
    root.fill(&WHITE).map_err(fig_err)?;
    let (_, q_hi) = range(curve.points.iter().map(|p| value(p, "q")).chain([0.0]));
    let (_, d_hi) = range(curve.points.iter().map(|p| value(p, "delta")).chain([0.0]));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..q_hi, 0.0..d_hi)
        .map_err(fig_err)?;
    chart
        .configure_mesh()
        .x_desc("flow rate q")
        .y_desc("precompression δ")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(fig_err)?;
    // Runs of equal kind, drawn solid (supercritical) or dashed (subcritical).
    let mut runs: Vec<(HopfKind, Vec<(f64, f64)>)> = Vec::new();
    for p in &curve.points {
        match runs.last_mut() {
            Some((k, pts)) if *k == p.kind => pts.push(qd(p)),
            _ => {
                let mut pts = runs
                    .last()
                    .map(|(_, v)| vec![*v.last().unwrap()])
                    .unwrap_or_default();
                pts.push(qd(p));
                runs.push((p.kind, pts));
            }
        }
    }
    let (sup, sub) = (RGBColor(31, 119, 180), RGBColor(214, 39, 40));
    let (mut sup_labelled, mut sub_labelled) = (false, false);
    for (kind, pts) in runs {
        if kind == HopfKind::Supercritical {
            let s = chart
                .draw_series(LineSeries::new(pts, sup.stroke_width(3)))
                .map_err(fig_err)?;
            if !sup_labelled {
                s.label("Hopf, supercritical (l1 < 0)")
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], sup.stroke_width(3))
                    });
                sup_labelled = true;
            }
        } else {
            let s = chart
                .draw_series(DashedLineSeries::new(pts, 10, 6, sub.stroke_width(3)))
                .map_err(fig_err)?;
            if !sub_labelled {
                s.label("Hopf, subcritical (l1 > 0)").legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], sub.stroke_width(3))
                });
                sub_labelled = true;
            }
        }
    }
    for b in &curve.bautin {
        let (q, d) = qd(b);
        chart
            .draw_series([EmptyElement::at((q, d))
                + Circle::new((0, 0), 7, BLACK.filled())
                + Text::new(
                    format!("Bautin (q = {q:.3}, δ = {d:.3})"),
                    (10, -18),
                    ("sans-serif", 15),
                )])
            .map_err(fig_err)?;
    }
    for ps in &curve.ends {
        let get = |n: &str| {
            ps.iter()
                .find(|(k, _)| k == n)
                .map(|v| v.1)
                .unwrap_or(f64::NAN)
        };
        let (q, d) = (get("q"), get("delta"));
        let text = if q == 0.0 {
            format!("end at q = 0, δ = {d:.4}")
        } else {
            format!("range end δ = {d:.3}")
        };
        // Labels near the right edge go to the left of their marker.
        let offset = if q > 0.7 * q_hi { (-150, 8) } else { (10, 4) };
        chart
            .draw_series([EmptyElement::at((q, d))
                + Rectangle::new([(-5, -5), (5, 5)], BLACK.filled())
                + Text::new(text, offset, ("sans-serif", 14))])
            .map_err(fig_err)?;
    }
    // Region labels: the equilibrium is stable to the right of the curve (larger flow).
    chart
        .draw_series([
            Text::new(
                "unstable equilibrium: self-oscillation",
                (0.04 * q_hi, 0.93 * d_hi),
                ("sans-serif", 16),
            ),
            Text::new(
                "stable equilibrium",
                (0.62 * q_hi, 0.12 * d_hi),
                ("sans-serif", 16),
            ),
        ])
        .map_err(fig_err)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(fig_err)?;
    root.present().map_err(fig_err)
}

/// Writes `hopf_curve.{png,svg}` into `dir`: the Hopf curve in the (q, δ) plane with its
/// super- and subcritical parts, Bautin points and ends.
pub fn hopf_curve(
    dir: &Path,
    valve: &poppet::model::Valve,
    curve: &poppet::equilibria::hopf_curve::HopfCurve,
) -> CliResult<()> {
    register_font();
    if curve.points.is_empty() {
        return Err(CliError("figure: the curve has no points".into()));
    }
    let p = valve.p;
    let title = format!(
        "Hopf curve of the relief valve (κ = {}, β = {})",
        p.kappa, p.beta
    );
    let png = dir.join("hopf_curve.png");
    draw_hopf(
        BitMapBackend::new(&png, (1100, 800)).into_drawing_area(),
        &title,
        curve,
    )?;
    let svg = dir.join("hopf_curve.svg");
    draw_hopf(
        SVGBackend::new(&svg, (1100, 800)).into_drawing_area(),
        &title,
        curve,
    )?;
    Ok(())
}

/// Colour of an attractor class in maps.
fn class_colour(class: &str) -> RGBColor {
    match class {
        "equilibrium" => RGBColor(190, 230, 190),
        "periodic" => RGBColor(120, 170, 230),
        "impacting-periodic-1" => RGBColor(255, 170, 60),
        "impacting-periodic-2" => RGBColor(230, 90, 40),
        "chatter-sticking" => RGBColor(90, 90, 90),
        "irregular" => RGBColor(200, 60, 170),
        c if c.starts_with("impacting-periodic-") => RGBColor(150, 40, 40),
        _ => RGBColor(255, 255, 255),
    }
}

fn draw_map<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    study: &poppet::study::MapStudy,
    cells: &poppet::study::MapClasses,
) -> CliResult<()> {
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
        .label_style(("sans-serif", 15))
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
    classes.sort();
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
    study: &poppet::study::MapStudy,
    cells: &poppet::study::MapClasses,
) -> CliResult<()> {
    register_font();
    let png = dir.join("map.png");
    draw_map(
        BitMapBackend::new(&png, (1160, 800)).into_drawing_area(),
        study,
        cells,
    )?;
    if cells.code.len() <= 100_000 {
        let svg = dir.join("map.svg");
        draw_map(
            SVGBackend::new(&svg, (1160, 800)).into_drawing_area(),
            study,
            cells,
        )?;
    }
    Ok(())
}

/// Writes `sweep.{png,svg}`: impact speeds (and maxima of the lift when there are no impacts)
/// against the swept parameter, one colour per sweep direction.
pub fn sweep(dir: &Path, param: &str, points: &[(f64, &'static str, f64)]) -> CliResult<()> {
    register_font();
    let draw = |root: DrawingArea<_, Shift>| -> CliResult<()> { draw_sweep(root, param, points) };
    let png = dir.join("sweep.png");
    draw(BitMapBackend::new(&png, (1200, 750)).into_drawing_area())?;
    let svg = dir.join("sweep.svg");
    draw_sweep(
        SVGBackend::new(&svg, (1200, 750)).into_drawing_area(),
        param,
        points,
    )
}

fn draw_sweep<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    param: &str,
    points: &[(f64, &'static str, f64)],
) -> CliResult<()> {
    root.fill(&WHITE).map_err(fig_err)?;
    let (x0, x1) = range(points.iter().map(|p| p.0));
    let (y0, y1) = range(points.iter().map(|p| p.2).chain([0.0]));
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
        .label_style(("sans-serif", 15))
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
        .draw()
        .map_err(fig_err)?;
    root.present().map_err(fig_err)
}

fn fate_colour(fate: &str, impacts: u64) -> RGBColor {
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

fn draw_geometry<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    basins: Option<(
        &poppet::sweep::Axis,
        &poppet::sweep::Axis,
        &[crate::geometry::BasinCell],
    )>,
    pts: &[poppet::geometry::preimages::PreimagePoint],
    lift_section: bool,
) -> CliResult<()> {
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
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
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
        .label_style(("sans-serif", 15))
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
                    [(c.2 - hx, c.3 - hy), (c.2 + hx, c.3 + hy)],
                    fate_colour(c.4, c.5).filled(),
                )
            }))
            .map_err(fig_err)?;
        for (label, colour) in [
            (
                "complete chatter (darker: fewer impacts)",
                fate_colour("complete", 0),
            ),
            ("incomplete chatter", fate_colour("incomplete", 0)),
        ] {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(fig_err)?
                .label(label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.filled())
                });
        }
    }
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
            let s = chart
                .draw_series(LineSeries::new(line, colour.stroke_width(2)))
                .map_err(fig_err)?;
            if first {
                s.label(format!("pre-image k = {k} of the grazing set"))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
                    });
                first = false;
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(fig_err)?;
    root.present().map_err(fig_err)
}

/// Writes `NAME.{png,svg}`: the basins (if given) with the pre-image curves over them.
pub fn geometry(
    dir: &Path,
    name: &str,
    valve: &poppet::model::Valve,
    basins: Option<(
        &poppet::sweep::Axis,
        &poppet::sweep::Axis,
        &[crate::geometry::BasinCell],
    )>,
    pts: &[poppet::geometry::preimages::PreimagePoint],
    lift_section: bool,
) -> CliResult<()> {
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
    let png = dir.join(format!("{name}.png"));
    draw_geometry(
        BitMapBackend::new(&png, (1100, 850)).into_drawing_area(),
        &title,
        basins,
        pts,
        lift_section,
    )?;
    let svg = dir.join(format!("{name}.svg"));
    draw_geometry(
        SVGBackend::new(&svg, (1100, 850)).into_drawing_area(),
        &title,
        basins,
        pts,
        lift_section,
    )?;
    Ok(())
}

fn draw_branch<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    param: &str,
    branch: &[poppet::orbits::OrbitPoint],
    eq: Option<&poppet::cont::Branch>,
) -> CliResult<()> {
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
    // Labels near the right edge go to the left of their marker.
    let offset = |x: f64| {
        if x > x0 + 0.7 * (x1 - x0) {
            (-190, 8)
        } else {
            (8, -16)
        }
    };
    let impacting = branch
        .first()
        .map(|p| p.max_position == f64::NEG_INFINITY || p.max_position == 0.0)
        .unwrap_or(false);
    let (_, y1) = range(
        branch
            .iter()
            .map(|p| p.amplitude)
            .chain(eq_pts.iter().map(|p| p.1))
            .chain([0.0]),
    );
    let mut chart = ChartBuilder::on(&root)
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
            "|y2| at impact (orbit), y1 (equilibrium)"
        } else {
            "max y1 (lift)"
        })
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(fig_err)?;
    let blue = RGBColor(31, 119, 180);
    // Runs of equal stability: solid stable, dashed unstable.
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut stable = branch.first().map(|p| p.stable).unwrap_or(true);
    let (mut said_s, mut said_u) = (false, false);
    let mut flush =
        |chart: &mut ChartContext<DB, _>, run: &[(f64, f64)], stable: bool| -> CliResult<()> {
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
    if !eq_pts.is_empty() {
        let grey = RGBColor(90, 90, 90);
        chart
            .draw_series(LineSeries::new(
                eq_pts.iter().map(|p| (p.0, p.1)),
                grey.stroke_width(2),
            ))
            .map_err(fig_err)?
            .label("equilibrium y1")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(2))
            });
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
        .position(SeriesLabelPosition::LowerLeft)
        .draw()
        .map_err(fig_err)?;
    root.present().map_err(fig_err)
}

/// Writes `branch.{png,svg}`: the orbit branch (maximum lift) with stability and special
/// points, and the equilibrium branch with its Hopf point when given.
pub fn branch_diagram(
    dir: &Path,
    param: &str,
    branch: &[poppet::orbits::OrbitPoint],
    eq: Option<&poppet::cont::Branch>,
) -> CliResult<()> {
    register_font();
    if branch.is_empty() {
        return Err(CliError("figure: the branch is empty".into()));
    }
    let png = dir.join("branch.png");
    draw_branch(
        BitMapBackend::new(&png, (1200, 800)).into_drawing_area(),
        param,
        branch,
        eq,
    )?;
    let svg = dir.join("branch.svg");
    draw_branch(
        SVGBackend::new(&svg, (1200, 800)).into_drawing_area(),
        param,
        branch,
        eq,
    )
}

fn draw_curves<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    name: &str,
    c: &[poppet::orbits::curves::CurvePoint],
    hopf: Option<&poppet::equilibria::hopf_curve::HopfCurve>,
) -> CliResult<()> {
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
        .label_style(("sans-serif", 15))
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
) -> CliResult<()> {
    register_font();
    if c.is_empty() {
        return Err(CliError("figure: the curve is empty".into()));
    }
    let png = dir.join("curve.png");
    draw_curves(
        BitMapBackend::new(&png, (1100, 800)).into_drawing_area(),
        name,
        c,
        hopf,
    )?;
    let svg = dir.join("curve.svg");
    draw_curves(
        SVGBackend::new(&svg, (1100, 800)).into_drawing_area(),
        name,
        c,
        hopf,
    )
}

fn draw_chart<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    study: &poppet::study::MapStudy,
    cells: &poppet::study::MapClasses,
    curves: &[poppet::study::chart::ChartCurve],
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
    let styles: [(&str, RGBColor, bool); 6] = [
        ("hopf-supercritical", RGBColor(20, 60, 160), false),
        ("hopf-subcritical", RGBColor(20, 60, 160), true),
        ("grazing", RGBColor(200, 0, 0), false),
        ("period-doubling", RGBColor(0, 120, 0), false),
        ("fold", RGBColor(150, 60, 0), true),
        ("sticking-onset", RGBColor(90, 0, 120), false),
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
    study: &poppet::study::MapStudy,
    cells: &poppet::study::MapClasses,
    curves: &[poppet::study::chart::ChartCurve],
    q: (f64, f64),
    d: (f64, f64),
) -> CliResult<()> {
    register_font();
    let png = dir.join("chart.png");
    draw_chart(
        BitMapBackend::new(&png, (1300, 850)).into_drawing_area(),
        study,
        cells,
        curves,
        q,
        d,
    )?;
    if cells.code.len() <= 100_000 {
        let svg = dir.join("chart.svg");
        draw_chart(
            SVGBackend::new(&svg, (1300, 850)).into_drawing_area(),
            study,
            cells,
            curves,
            q,
            d,
        )?;
    }
    Ok(())
}
