//! Output files of a run: streamed CSV tables written to `*.part` and renamed when complete,
//! atomic JSON, and a bounded, decimated copy of the trajectory for the figures.

use crate::error::{CliError, CliResult};
use poppet::sim::{Event, Observer};
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Creates the output folder and checks that it is writable.
pub fn prepare_dir(dir: &Path) -> CliResult<()> {
    fs::create_dir_all(dir).map_err(|e| {
        CliError(format!(
            "cannot create output folder {}: {e}",
            dir.display()
        ))
    })?;
    let probe = dir.join(".poppet-write-test");
    File::create(&probe)
        .and_then(|mut f| f.write_all(b"ok"))
        .map_err(|e| {
            CliError(format!(
                "output folder {} is not writable: {e}",
                dir.display()
            ))
        })?;
    let _ = fs::remove_file(probe);
    Ok(())
}

/// Checks, without creating it, that the output folder `dir` could be created and written:
/// it is a writable folder, or its nearest existing ancestor is.
pub fn check_writable(dir: &Path) -> CliResult<()> {
    let mut at = dir;
    loop {
        if at.exists() {
            if !at.is_dir() {
                return Err(CliError(format!(
                    "output folder {}: {} is not a folder",
                    dir.display(),
                    at.display()
                )));
            }
            let probe = at.join(".poppet-write-test");
            File::create(&probe).map_err(|e| {
                CliError(format!(
                    "output folder {} is not writable: {e}",
                    dir.display()
                ))
            })?;
            let _ = fs::remove_file(probe);
            return Ok(());
        }
        match at.parent() {
            Some(p) if !p.as_os_str().is_empty() => at = p,
            _ => return Ok(()),
        }
    }
}

/// Removes the files `names` of an earlier run from `dir` (those this run does not write, so
/// none sits beside the new summary as if it belonged to it).
pub fn remove_stale(dir: &Path, names: &[&str]) -> CliResult<()> {
    for f in names {
        let p = dir.join(f);
        if p.exists() {
            fs::remove_file(&p).map_err(|e| {
                CliError(format!(
                    "cannot remove the earlier run's {}: {e}",
                    p.display()
                ))
            })?;
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically (a temporary file renamed into place).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> CliResult<()> {
    let tmp = part_path(path);
    {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    fs::rename(&tmp, path)?;
    Ok(())
}

/// Writes `value` as pretty JSON to `path` atomically.
pub fn write_json<T: serde::Serialize + ?Sized>(path: &Path, value: &T) -> CliResult<()> {
    write_atomic(path, serde_json::to_string_pretty(value)?.as_bytes())
}

fn part_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".part");
    PathBuf::from(s)
}

/// A CSV table streamed to `NAME.part` and renamed to `NAME` by [`Table::finish`].
pub struct Table {
    w: csv::Writer<BufWriter<File>>,
    path: PathBuf,
}

impl Table {
    /// Starts a table with a header row.
    pub fn create(path: &Path, header: &[&str]) -> CliResult<Self> {
        let f = File::create(part_path(path))?;
        let mut w = csv::Writer::from_writer(BufWriter::new(f));
        w.write_record(header)?;
        Ok(Table {
            w,
            path: path.to_path_buf(),
        })
    }

    /// Writes one row of fields.
    pub fn row<I, S>(&mut self, fields: I) -> CliResult<()>
    where
        I: IntoIterator<Item = S>,
        S: AsRef<[u8]>,
    {
        self.w.write_record(fields)?;
        Ok(())
    }

    /// Writes one row of an optional text field followed by numbers, each formatted into a
    /// stack buffer (no allocation per value; the shortest form that round-trips, as [`num`]).
    pub fn row_nums(&mut self, first: Option<&str>, t: f64, values: &[f64]) -> CliResult<()> {
        if let Some(f) = first {
            self.w.write_field(f)?;
        }
        for &v in std::iter::once(&t).chain(values) {
            let mut b = NumBuf::default();
            use std::fmt::Write as _;
            let _ = write!(b, "{v:e}");
            self.w.write_field(b.as_bytes())?;
        }
        self.w.write_record(None::<&[u8]>)?;
        Ok(())
    }

    /// Flushes and renames the table into place.
    pub fn finish(mut self) -> CliResult<()> {
        self.w.flush()?;
        drop(self.w);
        fs::rename(part_path(&self.path), &self.path)?;
        Ok(())
    }
}

/// A bounded copy of a series: when full, every other point is dropped and the stride doubles.
#[derive(Debug, Clone)]
pub struct Decimated<T> {
    cap: usize,
    stride: u64,
    seen: u64,
    /// The kept points.
    pub points: Vec<T>,
}

impl<T> Decimated<T> {
    /// An empty series keeping at most `cap` points.
    pub fn new(cap: usize) -> Self {
        Decimated {
            cap: cap.max(2),
            stride: 1,
            seen: 0,
            points: Vec::new(),
        }
    }

    /// Offers one point.
    pub fn push(&mut self, p: T) {
        if self.seen.is_multiple_of(self.stride) {
            if self.points.len() >= self.cap {
                let mut i = 0;
                self.points.retain(|_| {
                    i += 1;
                    i % 2 == 1
                });
                self.stride *= 2;
                if !self.seen.is_multiple_of(self.stride) {
                    self.seen += 1;
                    return;
                }
            }
            self.points.push(p);
        }
        self.seen += 1;
    }
}

/// A number's text in a fixed buffer (the longest `{:e}` form of an f64 has 24 bytes).
#[derive(Default)]
struct NumBuf {
    b: [u8; 32],
    n: usize,
}

impl NumBuf {
    fn as_bytes(&self) -> &[u8] {
        &self.b[..self.n]
    }
}

impl std::fmt::Write for NumBuf {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let end = self.n + s.len();
        if end > self.b.len() {
            return Err(std::fmt::Error);
        }
        self.b[self.n..end].copy_from_slice(s.as_bytes());
        self.n = end;
        Ok(())
    }
}

/// Format a float for CSV: shortest representation that round-trips.
pub fn num(x: f64) -> String {
    format!("{x:e}")
}

/// Decimated trajectory samples kept for the figures.
pub type PlotSamples<const N: usize> = Decimated<(f64, [f64; N])>;
/// Decimated events (kind, time, state) kept for the figures.
pub type PlotEvents<const N: usize> = Decimated<(&'static str, f64, [f64; N])>;

/// The observer of `poppet simulate`: streams samples and events to CSV and keeps bounded
/// copies for the figures. The first i/o error is kept and reported after the run.
pub struct RunWriter<const N: usize> {
    pub trajectory: Option<Table>,
    pub events: Table,
    pub maxima: Table,
    pub chatter: Table,
    pub plot_samples: PlotSamples<N>,
    pub plot_events: PlotEvents<N>,
    pub io_error: Option<CliError>,
}

impl<const N: usize> RunWriter<N> {
    fn keep(&mut self, r: CliResult<()>) {
        if let (Err(e), None) = (r, &self.io_error) {
            self.io_error = Some(e);
        }
    }

    /// Finishes every table (renaming them into place).
    pub fn finish(self) -> CliResult<(PlotSamples<N>, PlotEvents<N>)> {
        if let Some(e) = self.io_error {
            return Err(e);
        }
        if let Some(t) = self.trajectory {
            t.finish()?;
        }
        self.events.finish()?;
        self.maxima.finish()?;
        self.chatter.finish()?;
        Ok((self.plot_samples, self.plot_events))
    }
}

impl<const N: usize> Observer<N> for RunWriter<N> {
    fn event(&mut self, e: &Event<N>) {
        let (t, y) = e.time_state();
        let vals = &y[..];
        let res = match e {
            Event::Maximum { .. } => self.maxima.row_nums(Some("maximum"), t, vals),
            Event::Chatter {
                t_start,
                t_end,
                impacts,
                complete,
                error,
                ..
            } => {
                let r = self.chatter.row([
                    num(*t_start),
                    num(*t_end),
                    impacts.to_string(),
                    complete.to_string(),
                    num(*error),
                ]);
                self.keep(r);
                self.events.row_nums(Some(e.kind()), t, vals)
            }
            _ => self.events.row_nums(Some(e.kind()), t, vals),
        };
        self.keep(res);
        if !matches!(e, Event::Maximum { .. }) {
            self.plot_events.push((e.kind(), t, y));
        }
    }

    fn sample(&mut self, t: f64, y: &[f64; N]) {
        if let Some(tr) = &mut self.trajectory {
            let res = tr.row_nums(None, t, y);
            self.keep(res);
        }
        self.plot_samples.push((t, *y));
    }
}
