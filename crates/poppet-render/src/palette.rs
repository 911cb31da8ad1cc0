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

/// Colours of motions bouncing on an upper stop with 1 to 4 impacts per period (cycling
/// beyond): sand to dark brown, each its own (they shared one).
const STOP_PERIODS: [(u8, u8, u8); 4] = [
    (240, 200, 150),
    (205, 150, 90),
    (160, 105, 50),
    (110, 70, 35),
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
            } else if let Some(k) = c.strip_prefix("impacting-stop-") {
                let k: usize = k.parse().unwrap_or(1);
                STOP_PERIODS[(k.max(1) - 1) % STOP_PERIODS.len()]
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

/// The style of a two-parameter curve kind (as
/// [`poppet::valve::studies::chart::ChartCurveKind::name`] writes it): colour, dashed, key
/// text. The chart, the Hopf-curve figure and the explorer draw every curve alike.
pub fn curve_style(kind: &str) -> Option<((u8, u8, u8), bool, &'static str)> {
    Some(match kind {
        "hopf-supercritical" => ((20, 60, 160), false, "Hopf, supercritical (l1 < 0)"),
        "hopf-subcritical" => ((20, 60, 160), true, "Hopf, subcritical (l1 > 0)"),
        "grazing" => ((200, 0, 0), false, "grazing of the Hopf cycle"),
        "period-doubling" => ((0, 120, 0), false, "period doubling (period-1 impacting)"),
        "fold" => ((150, 60, 0), true, "fold of cycles (from the Bautin point)"),
        "sticking-onset" => ((90, 0, 120), false, "end of sticking (located points)"),
        "pinned-border" => (
            (0, 110, 60),
            true,
            "pinned on the upper stop above this flow",
        ),
        _ => return None,
    })
}

/// The reading order of class names in a key: the equilibrium, smooth oscillation, impacting
/// orbits by their number of impacts per period, then the rest (not the text order, which
/// puts `impacting-periodic-16` before `-2`).
pub fn class_order(class: &str) -> (usize, usize, String) {
    let numbered = |prefix: &str| {
        class
            .strip_prefix(prefix)
            .and_then(|k| k.parse::<usize>().ok())
    };
    match class {
        "equilibrium" => (0, 0, String::new()),
        "periodic" => (1, 0, String::new()),
        _ => {
            if let Some(k) = numbered("impacting-periodic-") {
                (2, k, String::new())
            } else if let Some(k) = numbered("impacting-stop-") {
                (3, k, String::new())
            } else {
                (4, 0, class.to_string())
            }
        }
    }
}

/// The curve styles as a JSON object `{kind: {"colour": "#rrggbb", "dashed": bool, "label":
/// text}}` for the explorer.
pub fn curve_styles_json() -> String {
    let kinds = [
        "hopf-supercritical",
        "hopf-subcritical",
        "grazing",
        "period-doubling",
        "fold",
        "sticking-onset",
        "pinned-border",
    ];
    let body: Vec<String> = kinds
        .iter()
        .filter_map(|k| {
            let ((r, g, b), dashed, label) = curve_style(k)?;
            Some(format!(
                "\"{k}\": {{\"colour\": \"#{r:02x}{g:02x}{b:02x}\", \"dashed\": {dashed}, \"label\": \"{label}\"}}"
            ))
        })
        .collect();
    format!("{{{}}}", body.join(", "))
}

#[cfg(test)]
mod tests {
    use super::class_order;

    #[test]
    fn the_curve_styles_are_json_with_every_chart_curve() {
        let v: serde_json::Value = serde_json::from_str(&super::curve_styles_json()).unwrap();
        for k in [
            "hopf-supercritical",
            "grazing",
            "period-doubling",
            "fold",
            "sticking-onset",
        ] {
            assert!(v[k]["colour"].as_str().unwrap().starts_with('#'), "{k}");
        }
        assert_eq!(v["hopf-subcritical"]["dashed"], true);
    }

    #[test]
    fn classes_are_keyed_by_their_number_of_impacts_not_as_text() {
        let mut c = vec![
            "irregular",
            "impacting-periodic-16",
            "impacting-periodic-2",
            "periodic",
            "impacting-periodic-1",
            "equilibrium",
        ];
        c.sort_by_key(|s| class_order(s));
        assert_eq!(
            c,
            [
                "equilibrium",
                "periodic",
                "impacting-periodic-1",
                "impacting-periodic-2",
                "impacting-periodic-16",
                "irregular"
            ]
        );
    }
}
