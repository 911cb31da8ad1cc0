//! Shared helpers of the figures: the embedded font, writing PNG and SVG, padded ranges,
//! thinning of point clouds.

use crate::RenderError;
use plotters::prelude::*;
use poppet::sim::EventKind;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Draws one figure as `<stem>.png` and `<stem>.svg` in `dir` at `size`, calling
/// `draw(area, args…)` with each backend's drawing area; `svg if cond` skips the SVG when
/// `cond` is false (figures too dense for a vector file). Evaluates to the SVG's result.
macro_rules! png_and_svg {
    ($dir:expr, $stem:expr, $size:expr, $draw:ident($($arg:expr),* $(,)?)) => {
        png_and_svg!($dir, $stem, $size, svg if true, $draw($($arg),*))
    };
    ($dir:expr, $stem:expr, $size:expr, svg if $svg:expr, $draw:ident($($arg:expr),* $(,)?)) => {{
        let png = $dir.join(format!("{}.png", $stem));
        $draw(BitMapBackend::new(&png, $size).into_drawing_area(), $($arg),*)?;
        if $svg {
            let svg = $dir.join(format!("{}.svg", $stem));
            $draw(SVGBackend::new(&svg, $size).into_drawing_area(), $($arg),*)
        } else {
            Ok(())
        }
    }};
}
pub(crate) use png_and_svg;

pub(crate) fn fig_err<E: std::fmt::Display>(e: E) -> RenderError {
    RenderError(format!("figure: {e}"))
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

/// Marker style of an event kind.
pub(super) fn marker(kind: EventKind) -> Option<(RGBColor, &'static str)> {
    match kind {
        EventKind::Impact => Some((RGBColor(214, 39, 40), "impact")),
        EventKind::Graze => Some((RGBColor(148, 103, 189), "graze")),
        EventKind::Chatter => Some((RGBColor(255, 127, 14), "chatter end")),
        EventKind::Stick => Some((RGBColor(44, 160, 44), "stick")),
        EventKind::Release => Some((RGBColor(23, 190, 207), "release")),
        EventKind::Maximum => None,
    }
}

pub(super) type Samples = [(f64, [f64; 3])];
pub(super) type Events = [(EventKind, f64, [f64; 3])];

/// Tick text of an axis value: at most 12 significant digits, no "-0". Values below 1e-13 in
/// size are the rounding residue of a tick at zero (no figure has an axis that fine).
pub fn tick(v: &f64) -> String {
    let r: f64 = format!("{v:.11e}").parse().unwrap_or(*v);
    if r.abs() < 1e-13 {
        "0".into()
    } else if r.abs() >= 1e-4 && r.abs() < 1e7 {
        format!("{r}")
    } else {
        format!("{r:e}")
    }
}

/// Font size of tick labels and axis names in every figure.
pub const AXIS_FONT: u32 = 16;

/// The axes every figure shares: tick labels and axis names at [`AXIS_FONT`], tick text by
/// [`tick`].
pub trait FigureAxes {
    /// Applies the shared axis style.
    fn figure_axes(&mut self) -> &mut Self;
}

impl<DB: DrawingBackend> FigureAxes
    for plotters::chart::MeshStyle<
        '_,
        '_,
        plotters::coord::types::RangedCoordf64,
        plotters::coord::types::RangedCoordf64,
        DB,
    >
{
    fn figure_axes(&mut self) -> &mut Self {
        self.label_style(("sans-serif", AXIS_FONT))
            .axis_desc_style(("sans-serif", AXIS_FONT))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
    }
}

/// Pixel height of a legend box of `rows` entries in a `font`-pixel font, with its margins.
pub fn legend_px(rows: usize, font: u32) -> f64 {
    if rows == 0 {
        0.0
    } else {
        rows as f64 * (font as f64 + 9.0) + 24.0
    }
}

/// The range `y` raised at the top so that a legend of `rows` rows at the top of a plot
/// `plot_px` pixels high lies above every value of `y`: the legend never covers data.
pub fn headroom(y: (f64, f64), rows: usize, font: u32, plot_px: f64) -> (f64, f64) {
    let free = plot_px - legend_px(rows, font);
    if rows == 0 || free < 0.3 * plot_px {
        return y;
    }
    (y.0, y.0 + (y.1 - y.0) * plot_px / free)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_read_as_numbers_without_negative_zero() {
        assert_eq!(tick(&-0.0), "0");
        assert_eq!(tick(&-0.04), "-0.04");
        assert_eq!(tick(&(-0.5 + 0.05 * 10.0)), "0");
        assert_eq!(tick(&-5.551115123125783e-17), "0");
        assert_eq!(tick(&0.30000000000000004), "0.3");
        assert_eq!(tick(&2.0), "2");
        assert_eq!(tick(&-2.5), "-2.5");
        assert_eq!(tick(&1e-6), "1e-6");
    }

    #[test]
    fn headroom_leaves_the_legend_band_free() {
        let (lo, hi) = headroom((0.0, 1.0), 3, 14, 400.0);
        // The old top maps below the legend band.
        let band = legend_px(3, 14);
        assert!(((1.0 - lo) / (hi - lo) * 400.0 - (400.0 - band)).abs() < 1e-9);
        assert_eq!(headroom((0.0, 1.0), 0, 14, 400.0), (0.0, 1.0));
    }
}
