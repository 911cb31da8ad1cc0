//! `poppet map` and `poppet merge`: a two-parameter map of attractor classes, each grid point an
//! independent job run in parallel, appended to `map.csv` as it finishes (crash-safe), resumed
//! by rerunning the same command, shardable (`--shard i/n`) and merged from shards.

use crate::error::{CliError, CliResult};
use crate::map_files::{header, row, StudyFile};
use crate::output::{prepare_dir, write_json};
use crate::progress;
use clap::Args;
use poppet::sweep::{Axis, Grid, GridJob, Shard, WindowSettings};
use poppet::valve::studies::map::NAMES;
use poppet::valve::studies::{MapCell, MapClasses, MapStudy};
use poppet_render as figures;
use std::collections::BTreeMap;
use std::fs::{self, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Flags of `poppet map`. Each parameter takes a value or an axis `A:B:N`; exactly two must
/// be axes.
#[derive(Args, Debug, Clone)]
pub struct MapArgs {
    /// A physical valve file: the parameters that are not axes take its values, and the summary
    /// gives the axes in physical units (flow in l/min, set pressure in bar).
    #[arg(long, value_name = "FILE")]
    pub valve: Option<PathBuf>,
    /// Flow rate q: a value or an axis A:B:N [default: 2, or the valve file's].
    #[arg(long, allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Precompression δ: a value or an axis A:B:N [default: 10, or the valve file's].
    #[arg(long, allow_hyphen_values = true)]
    pub delta: Option<String>,
    /// Damping κ: a value or an axis A:B:N [default: 1.25, or the valve file's].
    #[arg(long, allow_hyphen_values = true)]
    pub kappa: Option<String>,
    /// Compressibility β: a value or an axis A:B:N [default: 20, or the valve file's].
    #[arg(long, allow_hyphen_values = true)]
    pub beta: Option<String>,
    /// Restitution r: a value or an axis A:B:N [default: 0.8, or the valve file's].
    #[arg(long, allow_hyphen_values = true)]
    pub r: Option<String>,
    /// The upper stop and the lift shape (fixed values, not axes).
    #[command(flatten)]
    pub extras: crate::valve_args::ValveExtras,
    /// Time discarded before classifying.
    #[arg(long, default_value_t = MapStudy::DEFAULT_WINDOW.transient)]
    pub transient: f64,
    /// Length of the classified window.
    #[arg(long, default_value_t = MapStudy::DEFAULT_WINDOW.window)]
    pub window: f64,
    /// Relative and absolute integration tolerance.
    #[arg(long, default_value_t = MapStudy::DEFAULT_TOL)]
    pub tol: f64,
    /// Run every point from two starts (near the equilibrium, and closed at half the opening
    /// pressure: a large excursion) and mark where a stable equilibrium coexists with an
    /// oscillation.
    #[arg(long)]
    pub probe: bool,
    /// Compute only shard i of n (points with index = i mod n).
    #[arg(long)]
    pub shard: Option<String>,
    /// Output folder (study.json, map.csv, map.png/svg).
    #[arg(long, default_value = "out/map")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Skip the figure.
    #[arg(long)]
    pub no_figures: bool,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
    /// Exit 0 even when points failed (they are marked `failed` in map.csv and counted in
    /// the summary).
    #[arg(long)]
    pub allow_missing: bool,
}

/// Flags of `poppet merge`.
#[derive(Args, Debug, Clone)]
pub struct MergeArgs {
    /// Shard output folders (each from `poppet map --shard i/n`).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output folder of the merged map.
    #[arg(long, default_value = "out/map")]
    pub out: PathBuf,
    /// Skip the figure.
    #[arg(long)]
    pub no_figures: bool,
}

fn parse_study(a: &MapArgs) -> CliResult<(MapStudy, Shard)> {
    let base = crate::valve_args::ValveArgs {
        valve: a.valve.clone(),
        extras: a.extras.clone(),
        ..Default::default()
    }
    .params()?;
    let given = [&a.q, &a.delta, &a.kappa, &a.beta, &a.r];
    let defaults = [base.q, base.delta, base.kappa, base.beta, base.r];
    let specs: Vec<String> = given
        .iter()
        .zip(defaults)
        .map(|(g, d)| g.as_ref().cloned().unwrap_or_else(|| d.to_string()))
        .collect();
    let mut fixed = BTreeMap::new();
    let mut axes = Vec::new();
    for (name, spec) in NAMES.iter().zip(&specs) {
        if spec.contains(':') {
            axes.push(Axis::parse(name, spec)?);
        } else {
            let v: f64 = spec.trim().parse().map_err(|_| {
                CliError(format!(
                    "--{name} '{spec}' is neither a number nor an axis A:B:N"
                ))
            })?;
            fixed.insert(name.to_string(), v);
        }
    }
    for (name, v) in poppet::valve::studies::map::extras(&base) {
        fixed.insert(name.to_string(), v);
    }
    if axes.len() != 2 {
        return Err(CliError(format!(
            "a map needs exactly two axes A:B:N (got {}): for example --q 0.1:10:100 --delta 1:20:100",
            axes.len()
        )));
    }
    let second = axes.pop().unwrap_or_else(|| unreachable!());
    let first = axes.pop().unwrap_or_else(|| unreachable!());
    let window = WindowSettings {
        transient: a.transient,
        window: a.window,
        ..MapStudy::DEFAULT_WINDOW
    };
    window.validate()?;
    if !(a.tol > 0.0 && a.tol < 1.0) {
        return Err(CliError(format!("--tol {} must lie in (0, 1)", a.tol)));
    }
    let study = MapStudy {
        poppet_version: env!("CARGO_PKG_VERSION").into(),
        fixed,
        grid: Grid::new(first, second)?,
        window,
        tol: a.tol,
        probe: a.probe,
    };
    // The window, the tolerance and every corner of the grid.
    study.validate()?;
    let shard = match &a.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::ALL,
    };
    Ok((study, shard))
}

/// What a map run computed: the points of the shard, those computed in this run (the rest
/// resumed), the wall time, and the points that failed.
#[derive(Debug, Clone, PartialEq)]
pub struct MapRun {
    /// Points of the shard.
    pub total: usize,
    /// Points computed in this run.
    pub computed: usize,
    /// Wall time of this run, in seconds.
    pub wall: f64,
    /// Points of the shard whose class is `failed` (this run's and resumed ones).
    pub failed: usize,
    /// The first failure of this run, as `point i: why`.
    pub first_failure: Option<String>,
}

impl MapRun {
    /// The failed points as one line (`None` when none failed).
    pub fn failure_line(&self) -> Option<String> {
        (self.failed > 0).then(|| {
            format!(
                "{} of {} map points failed{} (marked 'failed' in map.csv)",
                self.failed,
                self.total,
                self.first_failure
                    .as_ref()
                    .map(|f| format!(", first {f}"))
                    .unwrap_or_default()
            )
        })
    }
}

/// Streams the complete rows of `src` to `dst`: the header must match, a torn last line
/// (killed mid-write) or a malformed line is dropped, rows outside `shard` or already `done`
/// are errors. Marks the copied indices in `done`; returns how many were copied.
fn copy_rows(
    src: &Path,
    head: &str,
    grid: &Grid,
    dst: &mut impl Write,
    done: &mut [bool],
    shard: Shard,
) -> CliResult<usize> {
    let file = match fs::File::open(src) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e.into()),
    };
    let mut reader = BufReader::new(file);
    let mut line = String::new();
    reader.read_line(&mut line)?;
    if line.trim_end() != head {
        return Err(CliError(format!(
            "{} has another header: not this study",
            src.display()
        )));
    }
    let columns = head.split(',').count();
    let mut copied = 0;
    loop {
        line.clear();
        if reader.read_line(&mut line)? == 0 || !line.ends_with('\n') {
            break;
        }
        let row = line.trim_end();
        if row.split(',').count() != columns {
            continue;
        }
        let Some(index) = row.split(',').next().and_then(|i| i.parse::<usize>().ok()) else {
            continue;
        };
        if index >= done.len() || !shard.contains(index) {
            return Err(CliError(format!(
                "{}: row {index} is not in this study or shard",
                src.display()
            )));
        }
        if done[index] {
            return Err(CliError(format!(
                "{}: point {index} appears twice",
                src.display()
            )));
        }
        // A row whose coordinates are not its index's is dropped (and computed again).
        let (x, y) = grid.point(index);
        let mut cols = row.split(',').skip(1);
        let same = |c: Option<&str>, v: f64| {
            c.and_then(|c| c.parse::<f64>().ok())
                .is_some_and(|u| (u - v).abs() <= 1e-12 * (1.0 + v.abs()))
        };
        if !(same(cols.next(), x) && same(cols.next(), y)) {
            continue;
        }
        if let Err(why) = crate::map_files::check_row(row) {
            return Err(CliError(format!(
                "{}: row {index} is not a map row poppet writes ({why})",
                src.display()
            )));
        }
        done[index] = true;
        dst.write_all(row.as_bytes())?;
        dst.write_all(b"\n")?;
        copied += 1;
    }
    Ok(copied)
}

/// Rewrites `map.csv` in grid order, atomically and with bounded memory (one pass records
/// each row's byte offset, a second copies the rows in order), and returns the cells.
fn finalize(path: &Path, head: &str, len: usize) -> CliResult<MapClasses> {
    let mut offsets: Vec<(u64, u32)> = vec![(u64::MAX, 0); len];
    let mut cells = MapClasses::new(len);
    let mut reader = BufReader::new(fs::File::open(path)?);
    let mut line = String::new();
    let mut pos = reader.read_line(&mut line)? as u64;
    loop {
        line.clear();
        let n = reader.read_line(&mut line)?;
        if n == 0 {
            break;
        }
        let row = line.trim_end();
        let mut cols = row.split(',');
        if let Some(i) = cols.next().and_then(|c| c.parse::<usize>().ok()) {
            if i < len && offsets[i].0 == u64::MAX {
                offsets[i] = (pos, row.len() as u32);
                let class = cols.nth(2).unwrap_or("");
                cells.set(i, class, row.ends_with(",true"));
            }
        }
        pos += n as u64;
    }
    let tmp = path.with_extension("csv.part");
    {
        let mut src = fs::File::open(path)?;
        let mut out = BufWriter::new(fs::File::create(&tmp)?);
        out.write_all(head.as_bytes())?;
        out.write_all(b"\n")?;
        let mut buf = Vec::new();
        for &(off, n) in &offsets {
            if off == u64::MAX {
                continue;
            }
            buf.resize(n as usize, 0);
            src.seek(SeekFrom::Start(off))?;
            src.read_exact(&mut buf)?;
            out.write_all(&buf)?;
            out.write_all(b"\n")?;
        }
        out.flush()?;
        out.get_ref().sync_all()?;
    }
    fs::rename(&tmp, path)?;
    Ok(cells)
}

/// Replaces `map.csv` by its complete rows (a torn line dropped) and returns what is done.
fn recover(path: &Path, head: &str, grid: &Grid, shard: Shard) -> CliResult<(Vec<bool>, usize)> {
    let mut done = vec![false; grid.len()];
    let tmp = path.with_extension("csv.part");
    let mut out = BufWriter::new(fs::File::create(&tmp)?);
    out.write_all(head.as_bytes())?;
    out.write_all(b"\n")?;
    let n = copy_rows(path, head, grid, &mut out, &mut done, shard)?;
    out.flush()?;
    drop(out);
    fs::rename(&tmp, path)?;
    Ok((done, n))
}

/// Checks the flags, the study and the output folder, without computing.
pub fn check(a: &MapArgs) -> CliResult<()> {
    let (study, shard) = parse_study(a)?;
    resumable(&a.out, &StudyFile { study, shard })?;
    crate::output::check_writable(&a.out)
}

/// Whether the output folder resumes this very study and shard (true) or is new (false). A
/// folder holding another study, a malformed `study.json`, or map rows without a `study.json`
/// is refused: rows are never resumed under a study they were not computed for.
fn resumable(out: &Path, file: &StudyFile) -> CliResult<bool> {
    let study_path = out.join("study.json");
    match fs::read_to_string(&study_path) {
        Ok(text) => {
            let old: StudyFile = serde_json::from_str(&text)
                .map_err(|e| CliError(format!("{} is malformed: {e}", study_path.display())))?;
            if &old != file {
                return Err(CliError(format!(
                    "{} holds another study (or shard); use a new --out folder",
                    out.display()
                )));
            }
            Ok(true)
        }
        Err(_) => {
            let csv = out.join("map.csv");
            let has_rows = fs::metadata(&csv).is_ok_and(|m| m.len() > 0)
                || fs::metadata(csv.with_extension("csv.part")).is_ok_and(|m| m.len() > 0);
            if has_rows {
                return Err(CliError(format!(
                    "{} holds map rows but no study.json: they cannot be resumed; use a new --out folder",
                    out.display()
                )));
            }
            Ok(false)
        }
    }
}

/// Computes a map (resuming what is done) without printing: points of the shard, points
/// computed now, and the wall time.
pub fn compute_map(a: &MapArgs) -> CliResult<MapRun> {
    let (study, shard) = parse_study(a)?;
    let file = StudyFile {
        study: study.clone(),
        shard,
    };
    // One run at a time in a folder: the lock is taken before the folder's study is read.
    prepare_dir(&a.out)?;
    let _lock = crate::output::FolderLock::take(&a.out)?;
    let resume = resumable(&a.out, &file)?;
    if !resume {
        write_json(&a.out.join("study.json"), &file)?;
    }
    let head = header(&study).join(",");
    let csv_path = a.out.join("map.csv");
    // Keep the complete rows (dropping a torn line), then append the missing points.
    let (done, _) = recover(&csv_path, &head, &study.grid, shard)?;
    // The points still to compute are visited lazily: the grid is never materialised (the
    // `done` marks are one byte a point, at most 10 MB for the largest grid).
    let todo_count = (0..study.grid.len())
        .filter(|i| shard.contains(*i) && !done[*i])
        .count();
    let total = (0..study.grid.len()).filter(|i| shard.contains(*i)).count();
    let pb = progress::bar(total as u64, "map", a.quiet);
    pb.set_position((total - todo_count) as u64);
    let clock = std::time::Instant::now();
    let mut out = OpenOptions::new().append(true).open(&csv_path)?;
    // The first failure in grid order (rows arrive in grid order).
    let mut first_failure: Option<String> = None;
    let mut sink = |_: usize, cell: MapCell| -> Result<(), poppet::Error> {
        let r = row(&study, &cell);
        if first_failure.is_none() {
            first_failure = r.failure.clone();
        }
        out.write_all(r.line().as_bytes())
            .and_then(|_| out.flush())
            .map_err(|e| poppet::Error::Output(format!("{}: {e}", csv_path.display())))
    };
    let job = GridJob {
        len: study.grid.len(),
        shard,
        done: Some(&done),
    };
    study.run(job, &mut sink, &progress::BarObserver(pb.clone()))?;
    pb.finish_and_clear();
    let wall = clock.elapsed().as_secs_f64();
    // Complete: the rows in grid order.
    let cells = finalize(&csv_path, &head, study.grid.len())?;
    if !a.no_figures && shard == Shard::ALL {
        figures::map(&a.out, &study, &cells)?;
    }
    // A finished run holds every point of its shard.
    let held = (0..study.grid.len())
        .filter(|i| shard.contains(*i) && cells.code[*i] != u8::MAX)
        .count();
    if held != total {
        return Err(CliError(format!(
            "{} holds {held} of the shard's {total} points after the run: rerun the same command to complete it",
            csv_path.display()
        )));
    }
    let failed_code = cells.classes.iter().position(|c| c == "failed");
    let failed = (0..study.grid.len())
        .filter(|i| shard.contains(*i))
        .filter(|i| failed_code.is_some_and(|k| cells.code[*i] as usize == k))
        .count();
    Ok(MapRun {
        total,
        computed: todo_count,
        wall,
        failed,
        first_failure,
    })
}

/// Runs `poppet map`.
pub fn run(a: &MapArgs) -> CliResult<()> {
    let run = compute_map(a)?;
    let (total, computed, wall) = (run.total, run.computed, run.wall);
    let shard = match &a.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::ALL,
    };
    let csv_path = a.out.join("map.csv");
    let mut out = serde_json::json!({"points": total, "computed": computed, "wall_s": wall,
                                     "failed": run.failed, "first_failure": run.first_failure,
                                     "shard": shard, "out": a.out});
    let args = crate::valve_args::ValveArgs {
        valve: a.valve.clone(),
        ..Default::default()
    };
    let (study, _) = parse_study(a)?;
    crate::physical::attach(&mut out, &args, |u| {
        let axes: Vec<serde_json::Value> = [&study.grid.first, &study.grid.second]
            .iter()
            .map(|ax| match ax.name.as_str() {
                "q" => serde_json::json!({"axis": "q", "flow_l_per_min": [u.l_per_min(ax.from), u.l_per_min(ax.to)]}),
                "delta" => serde_json::json!({"axis": "delta", "set_pressure_bar": [u.bar(ax.from), u.bar(ax.to)]}),
                n => serde_json::json!({"axis": n}),
            })
            .collect();
        serde_json::json!({ "axes": axes })
    })?;
    if let Some(ph) = out.get("physical") {
        write_json(&a.out.join("physical.json"), ph)?;
    }
    if a.json {
        println!("{out}");
    } else {
        println!(
            "{} of {} points computed in {:.2} s ({} resumed), written to {}",
            computed,
            total,
            wall,
            total - computed,
            csv_path.display()
        );
    }
    match run.failure_line() {
        Some(line) if a.allow_missing => {
            eprintln!("poppet: missing: {line}");
            Ok(())
        }
        Some(line) => Err(CliError(format!(
            "{line} (the rest is written to {}; --allow-missing to accept)",
            a.out.display()
        ))),
        None => Ok(()),
    }
}

/// Checks the shards and the output folder of `poppet merge`, without merging.
pub fn check_merge(a: &MergeArgs) -> CliResult<()> {
    merge_plan(a).map(|_| ())
}

/// The shards to merge (every one of one study, each once) and the study; the output folder
/// is none of the shards and holds no other study.
#[allow(clippy::type_complexity)]
fn merge_plan(a: &MergeArgs) -> CliResult<(Vec<(PathBuf, StudyFile)>, MapStudy, usize)> {
    let mut files = Vec::new();
    for dir in &a.shards {
        let path = dir.join("study.json");
        let text =
            fs::read_to_string(&path).map_err(|e| CliError(format!("{}: {e}", path.display())))?;
        let f: StudyFile = serde_json::from_str(&text)
            .map_err(|e| CliError(format!("{} is malformed: {e}", path.display())))?;
        files.push((dir.clone(), f));
    }
    let Some((_, first)) = files.first() else {
        return Err(CliError("no shard folders given".into()));
    };
    let study = first.study.clone();
    let count = first.shard.count;
    let mut parts = std::collections::BTreeSet::new();
    for (dir, f) in &files {
        if f.study != study {
            return Err(CliError(format!(
                "{} belongs to another study",
                dir.display()
            )));
        }
        if f.shard.count != count {
            return Err(CliError(format!(
                "{}: shard count {} differs",
                dir.display(),
                f.shard.count
            )));
        }
        if !parts.insert(f.shard.part) {
            return Err(CliError(format!("shard {} given twice", f.shard.part)));
        }
    }
    if parts.len() != count {
        return Err(CliError(format!("{} of {count} shards given", parts.len())));
    }
    let canon = |p: &Path| fs::canonicalize(p).ok();
    if let Some(out) = canon(&a.out) {
        if a.shards.iter().any(|d| canon(d).as_ref() == Some(&out)) {
            return Err(CliError(format!(
                "--out {} is one of the shards: merge into a new folder",
                a.out.display()
            )));
        }
        let path = a.out.join("study.json");
        if let Ok(text) = fs::read_to_string(&path) {
            let same = serde_json::from_str::<StudyFile>(&text)
                .map(|f| f.study == study)
                .unwrap_or(false);
            if !same {
                return Err(CliError(format!(
                    "--out {} holds another study: merge into a new folder",
                    a.out.display()
                )));
            }
        } else if a.out.join("map.csv").exists() {
            return Err(CliError(format!(
                "--out {} holds map rows without a study.json: merge into a new folder",
                a.out.display()
            )));
        }
    }
    crate::output::check_writable(&a.out)?;
    Ok((files, study, count))
}

/// Runs `poppet merge`.
pub fn merge(a: &MergeArgs) -> CliResult<()> {
    let (files, study, count) = merge_plan(a)?;
    prepare_dir(&a.out)?;
    let _lock = crate::output::FolderLock::take(&a.out)?;
    let head = header(&study).join(",");
    let csv_path = a.out.join("map.csv");
    let tmp = csv_path.with_extension("csv.part");
    let mut done = vec![false; study.grid.len()];
    let mut total = 0;
    {
        let mut out = BufWriter::new(fs::File::create(&tmp)?);
        out.write_all(head.as_bytes())?;
        out.write_all(b"\n")?;
        for (dir, f) in &files {
            total += copy_rows(
                &dir.join("map.csv"),
                &head,
                &study.grid,
                &mut out,
                &mut done,
                f.shard,
            )?;
        }
        out.flush()?;
    }
    if total != study.grid.len() {
        let _ = fs::remove_file(&tmp);
        return Err(CliError(format!(
            "the shards hold {total} of {} points: finish them first (rerun each shard's command)",
            study.grid.len()
        )));
    }
    fs::rename(&tmp, &csv_path)?;
    let cells = finalize(&csv_path, &head, study.grid.len())?;
    let file = StudyFile {
        study: study.clone(),
        shard: Shard::ALL,
    };
    write_json(&a.out.join("study.json"), &file)?;
    if !a.no_figures {
        figures::map(&a.out, &study, &cells)?;
    }
    println!(
        "merged {count} shards, {total} points, into {}",
        a.out.display()
    );
    Ok(())
}
