//! The layers of ARCHITECTURE.md, checked on the manifests and the source: the library depends
//! on none of the shells; figures (`poppet-render`) on the library alone; the explorer
//! (`poppet-serve`) on the library and the figures; the command line on all three. Inside the
//! command line, a command imports only the shared modules (flags, files, progress, the valve's
//! flags), never another command, and nothing but `main` imports the report.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The workspace crates a crate depends on (normal dependencies).
fn ours(krate: &str) -> BTreeSet<String> {
    let text =
        std::fs::read_to_string(root().join("crates").join(krate).join("Cargo.toml")).unwrap();
    let manifest: toml::Table = toml::from_str(&text).unwrap();
    let mut deps = BTreeSet::new();
    let mut tables = vec![manifest.get("dependencies")];
    if let Some(t) = manifest.get("target").and_then(|t| t.as_table()) {
        for v in t.values() {
            tables.push(v.get("dependencies"));
        }
    }
    for t in tables.into_iter().flatten() {
        for name in t.as_table().unwrap().keys() {
            if name.starts_with("poppet") {
                deps.insert(name.clone());
            }
        }
    }
    deps
}

#[test]
fn each_crate_depends_only_on_the_layers_below_it() {
    let set = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
    assert_eq!(ours("poppet"), set(&[]));
    assert_eq!(ours("poppet-render"), set(&["poppet"]));
    assert_eq!(ours("poppet-serve"), set(&["poppet", "poppet-render"]));
    assert_eq!(
        ours("poppet-cli"),
        set(&["poppet", "poppet-render", "poppet-serve"])
    );
}

/// The CLI's modules a file imports (`crate::name`).
fn imports(path: &Path) -> BTreeSet<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let name: String = rest[i + 7..]
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                out.insert(name);
            }
            rest = &rest[i + 7..];
        }
    }
    out
}

#[test]
fn commands_import_shared_modules_never_each_other() {
    let src = root().join("crates/poppet-cli/src");
    // What every command may use.
    let shared: BTreeSet<&str> = [
        "error",
        "flags",
        "map_files",
        "output",
        "embed",
        "physical",
        "progress",
        "valve_args",
        "run_writer",
        "placement",
    ]
    .into();
    // The shells over the commands: `main` dispatches them, `poppet run` maps study files onto
    // their flags (and checks them through `main`), the report runs them, the tests compare them.
    let over: BTreeSet<&str> = ["main", "study", "report", "doors"].into();
    let mut commands = Vec::new();
    for e in std::fs::read_dir(&src).unwrap() {
        let p = e.unwrap().path();
        let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
        if p.extension().is_some_and(|x| x == "rs")
            && !shared.contains(stem.as_str())
            && !over.contains(stem.as_str())
        {
            commands.push((stem, p));
        }
    }
    assert!(commands.len() >= 15, "{commands:?}");
    let mut offences = Vec::new();
    for (name, path) in &commands {
        for m in imports(path) {
            if !shared.contains(m.as_str()) {
                offences.push(format!("{name} imports crate::{m}"));
            }
        }
    }
    for (name, path) in commands.iter().chain(
        shared
            .iter()
            .map(|s| (s.to_string(), src.join(format!("{s}.rs"))))
            .collect::<Vec<_>>()
            .iter(),
    ) {
        if imports(path).contains("report") {
            offences.push(format!("{name} imports the report"));
        }
    }
    // The shared modules import no command either.
    for s in &shared {
        for m in imports(&src.join(format!("{s}.rs"))) {
            if !shared.contains(m.as_str()) {
                offences.push(format!("{s} imports crate::{m}"));
            }
        }
    }
    assert!(offences.is_empty(), "{}", offences.join("\n"));
}

#[test]
fn figures_and_the_explorer_never_name_the_command_line() {
    for krate in ["poppet", "poppet-render", "poppet-serve"] {
        let mut stack = vec![root().join("crates").join(krate).join("src")];
        while let Some(dir) = stack.pop() {
            for e in std::fs::read_dir(dir).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "rs") {
                    let text = std::fs::read_to_string(&p).unwrap();
                    assert!(
                        !text.contains("poppet_cli"),
                        "{} names the CLI",
                        p.display()
                    );
                }
            }
        }
    }
}
