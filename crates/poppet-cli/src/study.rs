//! `poppet run study.toml`: a study file describes analyses as tables of the same flags the
//! commands take. Every run is checked before the first starts; an unknown key or a bad value is
//! reported with its line and column in the file.

use crate::error::{CliError, CliResult};
use clap::error::ContextKind;
use clap::{ArgAction, Args, CommandFactory, Parser};
use poppet::valve::ValveParams;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Flags of `poppet run`.
#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// The study file (TOML): an optional `[study]` table and one `[[run]]` table per analysis.
    pub file: PathBuf,
    /// Check the file and list the runs without running them.
    #[arg(long)]
    pub check: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    #[serde(default)]
    study: Header,
    #[serde(default)]
    run: Vec<Spanned<BTreeMap<Spanned<String>, Spanned<toml::Value>>>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct Header {
    /// A title, for messages.
    #[serde(default)]
    name: Option<String>,
    /// Base output folder: a run without `out` writes into `<out>/<run name>`.
    #[serde(default)]
    out: Option<PathBuf>,
    /// A physical valve file given to every run that takes `--valve` and has none of its own.
    #[serde(default)]
    valve: Option<PathBuf>,
}

/// Line and column (from 1) of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

struct Located<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Located<'_> {
    fn err(&self, span: std::ops::Range<usize>, msg: impl std::fmt::Display) -> CliError {
        let (l, c) = line_col(self.text, span.start);
        CliError(format!("{}:{l}:{c}: {msg}", self.path.display()))
    }
}

/// One checked run: its command line and where its keys are in the file.
struct Run {
    label: String,
    argv: Vec<OsString>,
    command: crate::Command,
    keys: Vec<(String, std::ops::Range<usize>)>,
    span: std::ops::Range<usize>,
}

/// The flag values of one TOML value: a scalar, or an array (joined by commas, or repeated for
/// a positional list).
fn values(v: &toml::Value, repeat: bool) -> Result<Vec<String>, String> {
    let scalar = |v: &toml::Value| -> Result<String, String> {
        match v {
            toml::Value::String(s) => Ok(s.clone()),
            toml::Value::Integer(i) => Ok(i.to_string()),
            toml::Value::Float(f) => Ok(f.to_string()),
            toml::Value::Boolean(b) => Ok(b.to_string()),
            other => Err(format!(
                "expected a number, string or boolean, got {}",
                other.type_str()
            )),
        }
    };
    match v {
        toml::Value::Array(a) => {
            let items = a.iter().map(scalar).collect::<Result<Vec<_>, _>>()?;
            Ok(if repeat { items } else { vec![items.join(",")] })
        }
        other => Ok(vec![scalar(other)?]),
    }
}

fn check_run(
    loc: &Located,
    header: &Header,
    index: usize,
    table: &Spanned<BTreeMap<Spanned<String>, Spanned<toml::Value>>>,
) -> CliResult<Run> {
    let span = table.span();
    let map = table.get_ref();
    let Some(cmd_value) = map.get("command") else {
        return Err(loc.err(
            span,
            "this [[run]] has no `command` key (e.g. command = \"simulate\")",
        ));
    };
    let Some(cmd_name) = cmd_value.get_ref().as_str() else {
        return Err(loc.err(cmd_value.span(), "`command` must be a string"));
    };
    let root = crate::Cli::command();
    let allowed: Vec<String> = root
        .get_subcommands()
        .map(|c| c.get_name().to_string())
        .filter(|n| !["run", "reproduce", "serve", "help"].contains(&n.as_str()))
        .collect();
    let Some(sub) = root
        .get_subcommands()
        .find(|c| c.get_name() == cmd_name && allowed.iter().any(|a| a == cmd_name))
    else {
        return Err(loc.err(
            cmd_value.span(),
            format!(
                "unknown command '{cmd_name}' (one of: {})",
                allowed.join(", ")
            ),
        ));
    };
    let label = match map.get("name") {
        Some(n) => match n.get_ref().as_str() {
            Some(s) if !s.is_empty() && !s.contains(['/', '\\']) && s != "." && s != ".." => {
                s.to_string()
            }
            _ => return Err(loc.err(n.span(), "`name` must be a plain folder name")),
        },
        None => format!("{:02}-{cmd_name}", index + 1),
    };
    let mut argv: Vec<OsString> = vec!["poppet".into(), cmd_name.into()];
    let mut keys = Vec::new();
    let mut has_out = false;
    let mut has_valve = false;
    let mut params = crate::valve_args::reference();
    for (k, v) in map {
        let key = k.get_ref().as_str();
        if key == "command" || key == "name" {
            continue;
        }
        let id = key.replace('_', "-");
        let Some(arg) = sub.get_arguments().find(|a| {
            a.get_long() == Some(id.as_str())
                || (a.is_positional() && a.get_id().as_str().replace('_', "-") == id)
        }) else {
            let known: Vec<String> = sub
                .get_arguments()
                .filter(|a| a.get_id() != "help")
                .map(|a| {
                    a.get_long()
                        .map(|l| l.replace('-', "_"))
                        .unwrap_or_else(|| a.get_id().to_string())
                })
                .collect();
            return Err(loc.err(
                k.span(),
                format!(
                    "unknown key `{key}` for {cmd_name} (known: {})",
                    known.join(", ")
                ),
            ));
        };
        keys.push((id.clone(), v.span()));
        has_out |= id == "out";
        has_valve |= id == "valve";
        let flag = matches!(arg.get_action(), ArgAction::SetTrue);
        if flag {
            match v.get_ref().as_bool() {
                Some(true) => argv.push(format!("--{id}").into()),
                Some(false) => {}
                None => {
                    return Err(loc.err(
                        v.span(),
                        format!("`{key}` is a switch: write true or false"),
                    ))
                }
            }
            continue;
        }
        let vals = values(v.get_ref(), arg.is_positional())
            .map_err(|e| loc.err(v.span(), format!("`{key}`: {e}")))?;
        // Valve parameters are checked here so the message points at the key.
        let number = v
            .get_ref()
            .as_float()
            .or(v.get_ref().as_integer().map(|i| i as f64));
        if let Some(x) = number {
            match id.as_str() {
                "q" => params.q = x,
                "delta" => params.delta = x,
                "kappa" => params.kappa = x,
                "beta" => params.beta = x,
                "r" => params.r = x,
                _ => {}
            }
            if ["q", "delta", "kappa", "beta", "r"].contains(&id.as_str()) {
                if let Err(e) =
                    ValveParams::new(params.kappa, params.delta, params.beta, params.q, params.r)
                {
                    return Err(loc.err(v.span(), format!("`{key}`: {e}")));
                }
            }
        }
        for s in vals {
            if arg.is_positional() {
                argv.push(s.into());
            } else {
                argv.push(format!("--{id}").into());
                argv.push(s.into());
            }
        }
    }
    let takes = |flag: &str| sub.get_arguments().any(|a| a.get_long() == Some(flag));
    if let (Some(base), false, true) = (&header.out, has_out, takes("out")) {
        argv.push("--out".into());
        argv.push(base.join(&label).into());
    }
    if let (Some(valve), false, true) = (&header.valve, has_valve, takes("valve")) {
        argv.push("--valve".into());
        argv.push(valve.clone().into());
    }
    let cli = crate::Cli::try_parse_from(&argv).map_err(|e| {
        let first = clap_message(&e);
        // clap names the offending flag as "--name <NAME>": point at that key.
        let named = e
            .get(ContextKind::InvalidArg)
            .map(|v| v.to_string())
            .unwrap_or_default();
        let at = keys
            .iter()
            .find(|(id, _)| named.starts_with(&format!("--{id} ")) || named == format!("--{id}"))
            .map(|(_, sp)| sp.clone())
            .unwrap_or(span.clone());
        loc.err(at, format!("[[run]] {label}: {first}"))
    })?;
    Ok(Run {
        label,
        argv,
        command: cli.command,
        keys,
        span,
    })
}

/// clap's message without its usage and help lines, on one line.
fn clap_message(e: &clap::Error) -> String {
    let msg = e.to_string();
    msg.lines()
        .take_while(|l| !l.trim().is_empty() && !l.starts_with("Usage:"))
        .map(|l| l.trim().trim_start_matches("error: "))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Points a run-time error at the key it names, when it names one.
fn locate(loc: &Located, run: &Run, e: CliError) -> CliError {
    for (id, span) in &run.keys {
        let under = id.replace('-', "_");
        if e.0.contains(&format!("parameter {id} "))
            || e.0.contains(&format!("--{id} "))
            || e.0.contains(&format!("{under} ="))
            || e.0.contains(&format!("{id} axis"))
        {
            return loc.err(span.clone(), format!("[[run]] {}: {}", run.label, e.0));
        }
    }
    loc.err(run.span.clone(), format!("[[run]] {}: {}", run.label, e.0))
}

/// Runs `poppet run`.
pub fn run(a: &RunArgs) -> CliResult<()> {
    let text = crate::valve_args::read_input(&a.file, "study file")?;
    let loc = Located {
        path: &a.file,
        text: &text,
    };
    let file: StudyFile = toml::from_str(&text)
        .map_err(|e| CliError(format!("study file {}", CliError::toml(&a.file, &text, &e))))?;
    if file.run.is_empty() {
        return Err(loc.err(0..0, "no [[run]] tables: nothing to do"));
    }
    let mut runs = Vec::new();
    for (i, t) in file.run.iter().enumerate() {
        runs.push(check_run(&loc, &file.study, i, t)?);
    }
    let mut seen = std::collections::HashSet::new();
    for r in &runs {
        if !seen.insert(r.label.clone()) {
            return Err(loc.err(r.span.clone(), format!("two runs are named '{}'", r.label)));
        }
    }
    // Every run is checked whole (flags, the files it reads, its output folder) before the
    // first one starts, so a bad third run never leaves the first two done.
    for r in &runs {
        crate::check(&r.command).map_err(|e| locate(&loc, r, e))?;
    }
    let title = file.study.name.as_deref().unwrap_or("study");
    let n = runs.len();
    for (i, r) in runs.into_iter().enumerate() {
        let line: Vec<String> = r
            .argv
            .iter()
            .map(|s| s.to_string_lossy().into_owned())
            .collect();
        eprintln!("[{}/{n}] {title}: {}", i + 1, line.join(" "));
        if a.check {
            continue;
        }
        let Run { command, .. } = &r;
        crate::dispatch(command.clone()).map_err(|e| locate(&loc, &r, e))?;
    }
    Ok(())
}
