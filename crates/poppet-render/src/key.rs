//! A colour key drawn beside a figure's plot (never over its data): titled groups of entries,
//! each a swatch (filled box, line, dashed line) and its text, wrapped to the key's width.

use super::common::fig_err;
use crate::RenderResult;
use plotters::coord::Shift;
use plotters::prelude::*;

/// How an entry's swatch looks.
#[derive(Clone, Copy)]
pub enum Swatch {
    /// A filled box (a region or cell colour).
    Fill(RGBColor),
    /// A solid line.
    Line(RGBColor),
    /// A dashed line.
    Dashed(RGBColor),
}

/// One group of the key: a title and its entries.
pub struct Group {
    /// Title (may be empty).
    pub title: String,
    /// Swatches and texts.
    pub entries: Vec<(Swatch, String)>,
}

/// Splits `text` into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split(' ') {
        let last = lines.last_mut().expect("one line");
        if !last.is_empty() && last.chars().count() + 1 + word.chars().count() > width {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

/// Draws the groups top-down in `area` (the strip beside the plot).
pub fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    groups: &[Group],
) -> RenderResult<()> {
    let width_px = area.dim_in_pixel().0 as f64;
    // About 0.55 em per character of the embedded sans-serif font at 14 px.
    let chars = ((width_px - 44.0) / (14.0 * 0.55)).max(12.0) as usize;
    let mut y = 24;
    for g in groups {
        if !g.title.is_empty() {
            area.draw(&Text::new(g.title.clone(), (8, y), ("sans-serif", 17)))
                .map_err(fig_err)?;
            y += 28;
        }
        for (swatch, text) in &g.entries {
            let (x0, mid) = (10, y + 8);
            match *swatch {
                Swatch::Fill(c) => {
                    area.draw(&Rectangle::new([(x0, y), (x0 + 22, y + 16)], c.filled()))
                }
                Swatch::Line(c) => area.draw(&PathElement::new(
                    vec![(x0, mid), (x0 + 22, mid)],
                    c.stroke_width(3),
                )),
                Swatch::Dashed(c) => {
                    for k in 0..3 {
                        area.draw(&PathElement::new(
                            vec![(x0 + 8 * k, mid), (x0 + 8 * k + 5, mid)],
                            c.stroke_width(3),
                        ))
                        .map_err(fig_err)?;
                    }
                    Ok(())
                }
            }
            .map_err(fig_err)?;
            for (i, line) in wrap(text, chars).iter().enumerate() {
                area.draw(&Text::new(
                    line.clone(),
                    (x0 + 30, y + 1 + 18 * i as i32),
                    ("sans-serif", 14),
                ))
                .map_err(fig_err)?;
                if i > 0 {
                    y += 18;
                }
            }
            y += 26;
        }
        y += 12;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::wrap;

    #[test]
    fn long_entries_wrap_at_spaces_within_the_width() {
        let lines = wrap("coexistence: stable valve and large oscillation (12)", 20);
        assert!(lines.len() > 1 && lines.iter().all(|l| l.chars().count() <= 20));
        assert_eq!(
            lines.join(" "),
            "coexistence: stable valve and large oscillation (12)"
        );
    }
}
