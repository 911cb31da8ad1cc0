//! The HTML report: sections of text, SVG figures and tables, with the parameters, versions
//! and timings. Small figures are inlined; large ones are images of the files beside the page
//! (the folder is the report). Nothing outside the folder is referenced.

use std::fmt::Write as _;
use std::path::Path;

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// One block of a section.
pub enum Block {
    /// A paragraph (escaped).
    Text(String),
    /// An SVG file (relative to the report folder) inlined as a figure with a caption.
    Figure {
        /// Path relative to the report folder.
        file: String,
        /// Caption (escaped).
        caption: String,
    },
    /// A table: header and rows (escaped).
    Table {
        /// Column titles.
        head: Vec<String>,
        /// Rows of cells.
        rows: Vec<Vec<String>>,
    },
    /// A failure note (escaped), shown in red.
    Failure(String),
}

/// A report section.
pub struct Section {
    /// Anchor id.
    pub id: String,
    /// Heading.
    pub title: String,
    /// Content.
    pub blocks: Vec<Block>,
    /// Wall time of the part, seconds.
    pub wall_s: f64,
}

/// The value of attribute `name` in an opening tag.
fn tag_attr<'t>(tag: &'t str, name: &str) -> Option<&'t str> {
    let i = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    let j = tag[i..].find('"')? + i;
    Some(&tag[i..j])
}

/// The width and height of an SVG file, from its opening tag.
fn svg_size(dir: &Path, file: &str) -> Option<(u32, u32)> {
    use std::io::Read;
    let mut head = [0u8; 1024];
    let n = std::fs::File::open(dir.join(file))
        .ok()?
        .read(&mut head)
        .ok()?;
    let text = String::from_utf8_lossy(&head[..n]);
    let tag = &text[text.find("<svg")?..];
    let px = |name| tag_attr(tag, name)?.trim_end_matches("px").parse().ok();
    Some((px("width")?, px("height")?))
}

/// The SVG text of `file`, ready to inline: the XML prolog removed and a viewBox added so it
/// scales with the page.
fn inline_svg(dir: &Path, file: &str) -> Option<String> {
    let text = std::fs::read_to_string(dir.join(file)).ok()?;
    let start = text.find("<svg")?;
    let mut svg = text[start..].to_string();
    let tag = &svg[..svg.find('>')?];
    if !tag.contains("viewBox") {
        if let (Some(w), Some(h)) = (tag_attr(tag, "width"), tag_attr(tag, "height")) {
            let view = format!(" viewBox=\"0 0 {w} {h}\"");
            svg.insert_str(4, &view);
        }
    }
    Some(svg)
}

/// SVG files up to this size are inlined in the page; larger ones are shown by their PNG,
/// embedded (the page copied alone shows every figure).
pub const INLINE_MAX_BYTES: u64 = 120_000;

/// Writes the report as one HTML string.
pub fn render(dir: &Path, title: &str, intro: &[Block], sections: &[Section]) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>{}</title><style>\
         body{{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}}\
         figure{{margin:1.2em 0}} figure svg,figure img{{width:100%;height:auto;border:1px solid #ddd}}\
         figcaption{{font-size:0.92em;color:#444}} table{{border-collapse:collapse;margin:0.8em 0;font-size:0.9em}}\
         td,th{{border:1px solid #ccc;padding:0.25em 0.6em;text-align:left}} th{{background:#f3f3f3}}\
         .fail{{color:#b00;font-weight:bold}} nav a{{margin-right:1em}}\
         </style></head><body>\n<h1>{}</h1>\n",
        esc(title),
        esc(title)
    );
    h.push_str("<nav>");
    for s in sections {
        let _ = write!(h, "<a href=\"#{}\">{}</a>", esc(&s.id), esc(&s.title));
    }
    h.push_str("</nav>\n");
    for b in intro {
        block(&mut h, dir, b);
    }
    for s in sections {
        let _ = writeln!(
            h,
            "<section id=\"{}\"><h2>{}</h2><p><small>computed in {:.1} s</small></p>",
            esc(&s.id),
            esc(&s.title),
            s.wall_s
        );
        for b in &s.blocks {
            block(&mut h, dir, b);
        }
        h.push_str("</section>\n");
    }
    h.push_str("</body></html>\n");
    h
}

fn block(h: &mut String, dir: &Path, b: &Block) {
    match b {
        Block::Text(t) => {
            let _ = writeln!(h, "<p>{}</p>", esc(t));
        }
        Block::Failure(t) => {
            let _ = writeln!(h, "<p class=\"fail\">{}</p>", esc(t));
        }
        Block::Figure { file, caption } => {
            let png = file.trim_end_matches(".svg").to_string() + ".png";
            let links = format!(
                "(<a href=\"{}\">SVG</a>, <a href=\"{}\">PNG</a>)",
                esc(file),
                esc(&png)
            );
            let size = std::fs::metadata(dir.join(file)).map(|m| m.len()).ok();
            let picture = match size {
                // Large figures are their PNG embedded (far smaller than such an SVG), so that
                // the page copied alone still shows them.
                Some(n) if n > INLINE_MAX_BYTES => {
                    // Its size from the SVG (so the page does not move as images load).
                    let (w, hgt) = svg_size(dir, file).unwrap_or((1200, 800));
                    crate::embed::png_uri(&dir.join(&png)).ok().map(|uri| {
                        format!(
                            "<img src=\"{uri}\" alt=\"{}\" width=\"{w}\" height=\"{hgt}\">",
                            esc(caption)
                        )
                    })
                }
                Some(_) => inline_svg(dir, file),
                None => None,
            };
            match picture {
                Some(p) => {
                    let _ = writeln!(
                        h,
                        "<figure data-file=\"{}\">{p}<figcaption>{} {links}</figcaption></figure>",
                        esc(file),
                        esc(caption),
                    );
                }
                None => {
                    let _ = writeln!(h, "<p class=\"fail\">figure {} is missing</p>", esc(file));
                }
            }
        }
        Block::Table { head, rows } => {
            h.push_str("<table><tr>");
            for c in head {
                let _ = write!(h, "<th>{}</th>", esc(c));
            }
            h.push_str("</tr>\n");
            for r in rows {
                h.push_str("<tr>");
                for c in r {
                    let _ = write!(h, "<td>{}</td>", esc(c));
                }
                h.push_str("</tr>\n");
            }
            h.push_str("</table>\n");
        }
    }
}
