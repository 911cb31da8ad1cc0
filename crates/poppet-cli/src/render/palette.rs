//! The one palette of attractor classes: the map and chart figures, the report and the
//! explorer (which gets it from the server) colour every class alike.

/// Colours of impacting orbits with 1 to 8 impacts per period (cycling beyond).
const PERIODS: [(u8, u8, u8); 8] = [
    (255, 170, 60),
    (230, 90, 40),
    (150, 40, 40),
    (140, 81, 10),
    (1, 102, 94),
    (84, 39, 136),
    (255, 215, 0),
    (53, 151, 143),
];

/// The colour of a class name (as [`poppet::sweep::Class::name`] writes it, or `failed`).
pub fn class_rgb(class: &str) -> (u8, u8, u8) {
    match class {
        "equilibrium" => (190, 230, 190),
        "periodic" => (120, 170, 230),
        "chatter-sticking" => (90, 90, 90),
        "pinned" => (26, 152, 80),
        "irregular" => (200, 60, 170),
        "failed" => (0, 0, 0),
        c => {
            if let Some(k) = c.strip_prefix("impacting-periodic-") {
                let k: usize = k.parse().unwrap_or(1);
                PERIODS[(k.max(1) - 1) % PERIODS.len()]
            } else if c.starts_with("impacting-stop-") {
                (240, 200, 150)
            } else {
                (255, 255, 255)
            }
        }
    }
}

/// The palette as a JSON object `{class: "#rrggbb"}` for the classes a map can hold (impacting
/// orbits up to 16 impacts per period, bouncing on a stop up to 8).
pub fn palette_json() -> String {
    let mut names: Vec<String> = [
        "equilibrium",
        "periodic",
        "chatter-sticking",
        "pinned",
        "irregular",
        "failed",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    names.extend((1..=16).map(|k| format!("impacting-periodic-{k}")));
    names.extend((1..=8).map(|k| format!("impacting-stop-{k}")));
    let body: Vec<String> = names
        .iter()
        .map(|n| {
            let (r, g, b) = class_rgb(n);
            format!("\"{n}\": \"#{r:02x}{g:02x}{b:02x}\"")
        })
        .collect();
    format!("{{{}}}", body.join(", "))
}
