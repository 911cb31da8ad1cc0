//! The layering, checked on the source: the generic modules (model traits, simulator,
//! stepper, continuation, orbits, sweeps, equilibria, studies) never name the valve in code, so
//! every analysis they offer works for any `ImpactingSystem`; the valve lives in its wing,
//! `valve/`. (Comments may use the valve as an example.)

use std::path::Path;

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn generic_modules_do_not_name_the_valve() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    for m in [
        "sim",
        "flow",
        "cont",
        "orbits",
        "sweep",
        "equilibria",
        "study",
        "geometry",
    ] {
        rust_files(&src.join(m), &mut files);
    }
    for f in ["mod.rs", "params.rs", "forced.rs", "normal_form.rs"] {
        files.push(src.join("model").join(f));
    }
    assert!(files.len() > 20, "{} files", files.len());
    let mut offences = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (i, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            if code.contains("Valve") || code.contains("valve") {
                offences.push(format!("{}:{}: {}", f.display(), i + 1, line.trim()));
            }
        }
    }
    assert!(
        offences.is_empty(),
        "generic code names the valve:\n{}",
        offences.join("\n")
    );
}
