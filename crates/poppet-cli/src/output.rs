//! Output files of a run: streamed CSV tables written to `*.part` and renamed when complete,
//! atomic JSON, and a bounded, decimated copy of the trajectory for the figures.

use crate::error::{CliError, CliResult};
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

/// An output folder held by one run: `.poppet-lock` (with the run's process id) exists while
/// the run writes there, and is removed when the run ends. A second run into the same folder
/// is refused; a lock left by a run that was killed (its process gone) is taken over.
#[derive(Debug)]
pub struct FolderLock {
    path: PathBuf,
}

impl FolderLock {
    /// Takes the folder `dir` (which must exist) for this run.
    pub fn take(dir: &Path) -> CliResult<FolderLock> {
        let path = dir.join(".poppet-lock");
        for _ in 0..2 {
            match fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let _ = write!(f, "{}", std::process::id());
                    return Ok(FolderLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = fs::read_to_string(&path)
                        .ok()
                        .and_then(|t| t.trim().parse::<u32>().ok());
                    match holder {
                        Some(pid) if alive(pid) => {
                            return Err(CliError(format!(
                                "output folder {} is in use by another poppet run (process {pid}): wait for it to end, or use another --out",
                                dir.display()
                            )))
                        }
                        // Left by a run that has ended (killed): take it over.
                        _ => {
                            let _ = fs::remove_file(&path);
                        }
                    }
                }
                Err(e) => {
                    return Err(CliError(format!(
                        "cannot lock output folder {}: {e}",
                        dir.display()
                    )))
                }
            }
        }
        Err(CliError(format!(
            "output folder {} is in use by another poppet run: use another --out",
            dir.display()
        )))
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
    }
}

/// Whether process `pid` is running (on Linux, from /proc; elsewhere every holder counts as
/// running, so a stale lock must be removed by hand, as the message says).
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    if cfg!(target_os = "linux") {
        Path::new(&format!("/proc/{pid}")).exists()
    } else {
        true
    }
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

/// A CSV table streamed to `NAME.part` and renamed to `NAME` by [`Table::finish`]. Fields are
/// quoted only where they must be (a comma, a quote or a line break inside), records end in
/// `\n`; numbers are written straight into the buffer.
pub struct Table {
    w: BufWriter<File>,
    path: PathBuf,
    /// A row gathered before it goes to the buffer (kept, so that its memory is reused).
    line: Vec<u8>,
}

/// Whether a field must be quoted: it holds a comma, a quote or a line break.
fn needs_quotes(f: &[u8]) -> bool {
    f.iter().any(|c| matches!(c, b',' | b'"' | b'\n' | b'\r'))
}

/// Appends one field, quoted (quotes doubled) only if it holds a comma, a quote or a line
/// break.
fn push_field(out: &mut Vec<u8>, f: &[u8]) {
    if needs_quotes(f) {
        out.push(b'"');
        for part in f.split_inclusive(|c| *c == b'"') {
            out.extend_from_slice(part);
            if part.last() == Some(&b'"') {
                out.push(b'"');
            }
        }
        out.push(b'"');
    } else {
        out.extend_from_slice(f);
    }
}

/// Appends one CSV row of fields to `out`.
pub fn push_row<I, S>(out: &mut Vec<u8>, fields: I)
where
    I: IntoIterator<Item = S>,
    S: AsRef<[u8]>,
{
    for (i, f) in fields.into_iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        push_field(out, f.as_ref());
    }
    out.push(b'\n');
}

/// Appends one CSV row of an optional text field followed by numbers to `out`, each number the
/// shortest text that reads back as it, formatted straight into `out` (no allocation per
/// value).
pub fn push_row_nums(out: &mut Vec<u8>, first: Option<&str>, t: f64, values: &[f64]) {
    if let Some(f) = first {
        push_field(out, f.as_bytes());
        out.push(b',');
    }
    // The longest number is 24 bytes, with its comma 25.
    out.reserve(25 * (values.len() + 1) + 1);
    let mut b = zmij::Buffer::new();
    out.extend_from_slice(format_num(&mut b, t).as_bytes());
    for &v in values {
        out.push(b',');
        out.extend_from_slice(format_num(&mut b, v).as_bytes());
    }
    out.push(b'\n');
}

impl Table {
    /// Starts a table with a header row.
    pub fn create(path: &Path, header: &[&str]) -> CliResult<Self> {
        let f = File::create(part_path(path))?;
        let mut t = Table {
            w: BufWriter::with_capacity(1 << 16, f),
            path: path.to_path_buf(),
            line: Vec::with_capacity(512),
        };
        t.row(header)?;
        Ok(t)
    }

    /// Writes one row of fields.
    pub fn row<I, S>(&mut self, fields: I) -> CliResult<()>
    where
        I: IntoIterator<Item = S>,
        S: AsRef<[u8]>,
    {
        self.line.clear();
        push_row(&mut self.line, fields);
        self.w.write_all(&self.line)?;
        Ok(())
    }

    /// Writes rows already formatted (by [`push_row`] or [`push_row_nums`]).
    pub fn append(&mut self, rows: &[u8]) -> CliResult<()> {
        self.w.write_all(rows)?;
        Ok(())
    }

    /// Flushes and renames the table into place.
    pub fn finish(mut self) -> CliResult<()> {
        self.w.flush()?;
        drop(self.w);
        // The earlier run's table is removed first: renaming over an existing file makes
        // ext4 (auto_da_alloc) allocate and start writing the new file's blocks at once,
        // which costs more than writing the table itself. A reader still sees either no
        // table or a whole one.
        match fs::remove_file(&self.path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e.into()),
            _ => {}
        }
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

/// The shortest text that reads back as `v` (`NaN`, `inf` and `-inf` for the others), in
/// `buf`.
pub fn format_num(buf: &mut zmij::Buffer, v: f64) -> &str {
    if v.is_finite() {
        buf.format_finite(v)
    } else if v.is_nan() {
        "NaN"
    } else if v > 0.0 {
        "inf"
    } else {
        "-inf"
    }
}

/// Format a float for CSV: the shortest representation that round-trips.
pub fn num(x: f64) -> String {
    format_num(&mut zmij::Buffer::new(), x).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A field as CSV: quoted, quotes doubled, only where it holds a comma, a quote or a
    /// line break.
    fn csv_field(f: &str) -> String {
        if f.contains([',', '"', '\n', '\r']) {
            format!("\"{}\"", f.replace('"', "\"\""))
        } else {
            f.to_string()
        }
    }

    /// A number drawn from every kind of `f64`: random bit patterns (subnormals, NaNs and
    /// both infinities among them), signed zeros, integers and short decimals.
    fn draw(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        let r = *state;
        match r % 8 {
            0 => f64::from_bits(r.rotate_left(17)),
            1 => [
                0.0,
                -0.0,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NAN,
                f64::MIN_POSITIVE,
            ][(r >> 8) as usize % 6],
            2 => ((r >> 8) % 1000) as f64,
            3 => ((r >> 8) % 100_000) as f64 * 1e-3,
            4 => f64::from_bits(r >> 12 | 0x0000_0000_0000_0001),
            _ => (r >> 11) as f64 / (1u64 << 53) as f64 * 10f64.powi((r % 40) as i32 - 20),
        }
    }

    /// The significant digits of a number's text (sign, point, exponent and the zeros
    /// before the first and after the last nonzero digit left out).
    fn digits(text: &str) -> String {
        let mantissa = text.split(['e', 'E']).next().unwrap_or("");
        let d: String = mantissa.chars().filter(char::is_ascii_digit).collect();
        d.trim_start_matches('0').trim_end_matches('0').to_string()
    }

    #[test]
    fn rows_of_numbers_are_the_shortest_text_that_reads_back() {
        // Enough rows to cross many blocks, with rows of 1 to 40 numbers and first fields
        // short, long, quoted or absent.
        let dir = std::env::temp_dir().join(format!("poppet-table-test-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        let firsts = [
            None,
            Some("impact"),
            Some("a,b"),
            Some("say \"hi\""),
            Some("a field longer than thirty-two bytes, and with a comma"),
            Some(""),
        ];
        let mut table = Table::create(&path, &["kind", "t"]).unwrap();
        let mut expected = String::from("kind,t\n");
        let mut rows = Vec::new();
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        // Rows gathered in pieces of irregular size, each appended whole.
        let mut piece = Vec::new();
        for i in 0..40_000usize {
            let first = firsts[i % firsts.len()];
            let t = draw(&mut state);
            let values: Vec<f64> = (0..(i * 7919) % 40).map(|_| draw(&mut state)).collect();
            push_row_nums(&mut piece, first, t, &values);
            if (i * 7919) % 701 < 3 || i == 39_999 {
                table.append(&piece).unwrap();
                piece.clear();
            }
            let mut line: Vec<String> = first.map(csv_field).into_iter().collect();
            line.extend(std::iter::once(&t).chain(&values).map(|&v| num(v)));
            expected.push_str(&line.join(","));
            expected.push('\n');
            rows.push((first.is_some(), t, values));
        }
        table.finish().unwrap();
        let text = fs::read_to_string(&path).unwrap();
        fs::remove_dir_all(&dir).unwrap();
        // The buffer holds 64 KiB.
        assert!(text.len() > 10 << 16, "only {} bytes", text.len());
        assert!(
            text == expected,
            "the table differs from its rows joined by hand"
        );
        // Every number reads back as itself (NaN as a NaN).
        for (line, (has_first, t, values)) in text.lines().skip(1).zip(&rows) {
            let fields: Vec<&str> = line.rsplitn(1 + values.len() + 1, ',').collect();
            let nums: Vec<f64> = fields[..1 + values.len()]
                .iter()
                .rev()
                .map(|f| f.parse().unwrap())
                .collect();
            let texts = fields[..1 + values.len()].iter().rev();
            for ((got, want), text) in nums.iter().zip(std::iter::once(t).chain(values)).zip(texts)
            {
                assert!(
                    got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                    "{want:e} read back as {got:e} in {line:?}"
                );
                // As few significant digits as the standard library's shortest form (the
                // last digit may differ where two texts of that length read back the same).
                if want.is_finite() && *want != 0.0 {
                    let std = format!("{want:e}");
                    assert_eq!(digits(text).len(), digits(&std).len(), "{text} for {std}");
                }
            }
            assert_eq!(fields.len() > 1 + values.len(), *has_first, "{line:?}");
        }
    }
}
