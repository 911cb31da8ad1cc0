//! The observer of `poppet simulate`: samples and events are gathered in batches of plain
//! numbers and formatted to CSV on a writer thread, so that on a machine with a second core
//! the files cost the run little more than the engine. Batches are formatted by whichever
//! thread is free (the writer during the run; the run too once it has ended, or while the
//! queue is full) and appended to the tables in the order the run made them. Memory stays
//! bounded: at most [`QUEUED`] batches wait to be formatted.

use crate::error::{CliError, CliResult};
use crate::output::{num, push_row, push_row_nums, Decimated, Table};
use crate::placement;
use poppet::sim::{Event, EventKind, Observer};
use poppet_render::Bands;
use std::collections::{BTreeMap, VecDeque};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;

/// Records per batch handed to the writer (40 kB for a three-dimensional model, below the
/// allocator's threshold for mapping fresh pages).
const BATCH: usize = 1024;
/// Batches that may wait to be formatted before the run formats the oldest itself (2.6 MB of
/// records for a three-dimensional model). The writer formats more slowly than the engine
/// runs where nearly every step is an event (case b: 5.3 ms against 2.8): a run that may run
/// ahead ends first, and then formats alongside the writer.
pub const QUEUED: usize = 64;
/// How long the idle writer sleeps before it looks for work again. The run does not wake it
/// for every batch (only when it ends): a wake-up is a call into the system that lands on the
/// run's own time (case b summed afresh, 315 batches at `--t-end 20000`: about 8 µs each).
const POLL: std::time::Duration = std::time::Duration::from_micros(100);

/// Decimated trajectory samples kept for the figures.
pub type PlotSamples<const N: usize> = Decimated<(f64, [f64; N])>;
/// Decimated events (kind, time, state) kept for the figures.
pub type PlotEvents<const N: usize> = Decimated<(EventKind, f64, [f64; N])>;

/// One row of one of the run's tables, as numbers (40 bytes for a three-dimensional model:
/// the writer reads every byte the run wrote, from the other core).
#[derive(Debug, Clone)]
enum Record<const N: usize> {
    Sample(f64, [f64; N]),
    Event(EventKind, f64, [f64; N]),
    Maximum(f64, [f64; N]),
    /// Boxed: a chatter row is rare and larger than the others.
    Chatter(Box<ChatterRow>),
}

/// One row of `chatter.csv`.
#[derive(Debug, Clone, Copy)]
struct ChatterRow {
    t_first: f64,
    t_start: f64,
    t_end: f64,
    impacts: u64,
    complete: bool,
    error: f64,
}

/// The CSV tables of a run.
pub struct RunTables {
    /// `trajectory.csv`, unless the trajectory is not written.
    pub trajectory: Option<Table>,
    /// `events.csv`: every event but the maxima.
    pub events: Table,
    /// `maxima.csv`, unless the maxima are not located.
    pub maxima: Option<Table>,
    /// `chatter.csv`: one row per summed chatter sequence.
    pub chatter: Table,
}

/// One batch formatted: the rows for each table, in the order of [`RunTables`]' fields.
type Formatted = [Vec<u8>; 4];

/// Which tables are written (the others' rows are not formatted).
#[derive(Clone, Copy)]
struct Written {
    trajectory: bool,
    maxima: bool,
}

/// Formats one batch's rows into `out`.
fn format_batch<const N: usize>(batch: &[Record<N>], which: Written, out: &mut Formatted) {
    let [trajectory, events, maxima, chatter] = out;
    for r in batch {
        match r {
            Record::Sample(t, y) => {
                if which.trajectory {
                    push_row_nums(trajectory, None, *t, y);
                }
            }
            Record::Event(kind, t, y) => push_row_nums(events, Some(kind.name()), *t, y),
            Record::Maximum(t, y) => {
                if which.maxima {
                    push_row_nums(maxima, Some("maximum"), *t, y);
                }
            }
            Record::Chatter(row) => {
                let ChatterRow {
                    t_first,
                    t_start,
                    t_end,
                    impacts,
                    complete,
                    error,
                } = &**row;
                push_row(
                    chatter,
                    [
                        num(*t_first),
                        num(*t_start),
                        num(*t_end),
                        impacts.to_string(),
                        complete.to_string(),
                        num(*error),
                    ],
                )
            }
        }
    }
}

impl RunTables {
    fn which(&self) -> Written {
        Written {
            trajectory: self.trajectory.is_some(),
            maxima: self.maxima.is_some(),
        }
    }

    fn append(&mut self, f: &Formatted) -> CliResult<()> {
        if let Some(t) = &mut self.trajectory {
            t.append(&f[0])?;
        }
        self.events.append(&f[1])?;
        if let Some(m) = &mut self.maxima {
            m.append(&f[2])?;
        }
        self.chatter.append(&f[3])
    }

    fn finish(self) -> CliResult<()> {
        if let Some(t) = self.trajectory {
            t.finish()?;
        }
        if let Some(m) = self.maxima {
            m.finish()?;
        }
        self.events.finish()?;
        self.chatter.finish()
    }
}

/// What the run and the writer share.
struct Queue<const N: usize> {
    /// Batches waiting to be formatted, oldest first, with their numbers.
    waiting: VecDeque<(u64, Vec<Record<N>>)>,
    /// Batches formatted and not yet appended, by number.
    formatted: BTreeMap<u64, Formatted>,
    /// Batches handed over so far.
    handed: u64,
    /// The number of the next batch to append.
    next: u64,
    /// Batches being formatted now.
    formatting: usize,
    /// Whether a thread is appending (the others leave it to that one, so the order holds).
    appending: bool,
    /// The run has handed over its last batch.
    closed: bool,
    /// The run waits for the writer's last batch (only then is it woken after an append).
    run_waits: bool,
    /// Stop: the run failed, or a table could not be written.
    stop: bool,
    /// The first i/o error.
    failed: Option<CliError>,
    /// Emptied batches and buffers, for reuse.
    spare_batches: Vec<Vec<Record<N>>>,
    spare_rows: Vec<Formatted>,
}

struct Shared<const N: usize> {
    queue: Mutex<Queue<N>>,
    /// Signalled when a batch is handed over or the run ends (the writer waits for work).
    work: Condvar,
    /// Signalled when a batch has been appended (the run waits for the last).
    appended: Condvar,
    tables: Mutex<Option<RunTables>>,
    which: Written,
}

/// A lock that a thread which panicked while holding it does not make unusable (the other
/// thread then reports the writer as stopped).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl<const N: usize> Shared<N> {
    /// Formats the oldest waiting batch and appends whatever is next in order, if a batch is
    /// waiting; `false` (the lock handed back untouched) if none is.
    fn format_one<'a>(
        &'a self,
        mut q: MutexGuard<'a, Queue<N>>,
    ) -> (bool, MutexGuard<'a, Queue<N>>) {
        // Formatted batches waiting for the disk count against the bound too.
        if q.stop || q.formatted.len() >= QUEUED {
            return (false, q);
        }
        let Some((number, mut batch)) = q.waiting.pop_front() else {
            return (false, q);
        };
        q.formatting += 1;
        let mut rows = q.spare_rows.pop().unwrap_or_default();
        drop(q);
        format_batch(&batch, self.which, &mut rows);
        batch.clear();
        let mut q = lock(&self.queue);
        q.formatting -= 1;
        q.spare_batches.push(batch);
        q.formatted.insert(number, rows);
        (true, self.append_ready(q))
    }

    /// The run waits until a batch has been appended (or 20 ms have passed). Once the
    /// writer has ended there is nothing to wait for: the run goes on by itself, unless a
    /// batch is still being formatted or appended, which the writer then left unfinished (a
    /// panic): the run stops too, with that error.
    fn wait_for_append<'a>(
        &'a self,
        writer: Option<&JoinHandle<()>>,
        mut q: MutexGuard<'a, Queue<N>>,
    ) -> MutexGuard<'a, Queue<N>> {
        if writer.is_none_or(|w| w.is_finished()) {
            if q.formatting > 0 || q.appending {
                q.failed
                    .get_or_insert(CliError("the file writer stopped unexpectedly".into()));
                q.stop = true;
            }
            return q;
        }
        q.run_waits = true;
        let mut q = self
            .appended
            .wait_timeout(q, std::time::Duration::from_millis(20))
            .unwrap_or_else(|e| e.into_inner())
            .0;
        q.run_waits = false;
        q
    }

    /// Appends the formatted batches that are next in order, unless another thread is at it
    /// (it appends these too before it stops).
    fn append_ready<'a>(&'a self, mut q: MutexGuard<'a, Queue<N>>) -> MutexGuard<'a, Queue<N>> {
        if q.appending {
            return q;
        }
        loop {
            let next = q.next;
            let Some(mut rows) = q.formatted.remove(&next) else {
                break;
            };
            q.appending = true;
            q.next += 1;
            drop(q);
            let done = match lock(&self.tables).as_mut() {
                Some(t) => t.append(&rows),
                None => Ok(()),
            };
            rows.iter_mut().for_each(Vec::clear);
            q = lock(&self.queue);
            q.spare_rows.push(rows);
            if let Err(e) = done {
                q.failed.get_or_insert(e);
                q.stop = true;
            }
        }
        q.appending = false;
        if q.run_waits {
            self.appended.notify_all();
        }
        q
    }
}

/// The writer thread: formats and appends batches until the run has ended and none waits.
fn write_batches<const N: usize>(shared: &Shared<N>) {
    let mut q = lock(&shared.queue);
    loop {
        let (formatted, back) = shared.format_one(q);
        q = back;
        if formatted {
            continue;
        }
        // Batches may still wait while as many formatted ones wait for the disk.
        if q.stop || (q.closed && q.waiting.is_empty()) {
            return;
        }
        q = shared
            .work
            .wait_timeout(q, POLL)
            .unwrap_or_else(|e| e.into_inner())
            .0;
    }
}

/// The observer of `poppet simulate`: streams samples and events to the CSV tables (on a
/// writer thread) and keeps bounded copies for the figures. An i/o error is reported by
/// [`RunWriter::finish`], after the run.
pub struct RunWriter<const N: usize> {
    batch: Vec<Record<N>>,
    shared: Arc<Shared<N>>,
    writer: Option<JoinHandle<()>>,
    plot_samples: PlotSamples<N>,
    plot_events: PlotEvents<N>,
    bands: Bands,
    last_t: f64,
    keep_plots: bool,
}

impl<const N: usize> RunWriter<N> {
    /// Starts the writer thread on `tables`; `keep_plots` keeps the decimated copies of at
    /// most `max_samples` samples and `max_events` events (figures, the physical summary).
    pub fn start(
        tables: RunTables,
        keep_plots: bool,
        max_samples: usize,
        max_events: usize,
    ) -> CliResult<Self> {
        let shared = Arc::new(Shared {
            queue: Mutex::new(Queue {
                waiting: VecDeque::new(),
                formatted: BTreeMap::new(),
                handed: 0,
                next: 0,
                formatting: 0,
                appending: false,
                closed: false,
                run_waits: false,
                stop: false,
                failed: None,
                spare_batches: Vec::new(),
                spare_rows: Vec::new(),
            }),
            work: Condvar::new(),
            appended: Condvar::new(),
            which: tables.which(),
            tables: Mutex::new(Some(tables)),
        });
        let run_core = placement::current_core();
        let theirs = Arc::clone(&shared);
        let writer = std::thread::Builder::new()
            .name("csv-writer".into())
            .spawn(move || {
                // Off the run's core for the whole run (see `placement`): woken by the run, it
                // is not moved onto the run's core.
                let _away = run_core.and_then(placement::away_from);
                write_batches(&theirs)
            })
            .map_err(|e| CliError(format!("cannot start the file writer: {e}")))?;
        Ok(RunWriter {
            batch: Vec::with_capacity(BATCH),
            shared,
            writer: Some(writer),
            plot_samples: Decimated::new(max_samples),
            plot_events: Decimated::new(max_events),
            bands: Bands::default(),
            last_t: f64::NEG_INFINITY,
            keep_plots,
        })
    }

    fn push(&mut self, r: Record<N>) {
        self.batch.push(r);
        if self.batch.len() >= BATCH {
            self.hand_over();
        }
    }

    /// Queues the current batch for formatting and continues in a recycled one; while
    /// [`QUEUED`] batches wait, the run formats the oldest itself.
    fn hand_over(&mut self) {
        let shared = Arc::clone(&self.shared);
        let sh = &*shared;
        let mut q = lock(&sh.queue);
        while q.waiting.len() >= QUEUED && !q.stop {
            let (formatted, back) = sh.format_one(q);
            q = back;
            if !formatted {
                // As many formatted batches wait for the disk: wait until one is appended.
                q = sh.wait_for_append(self.writer.as_ref(), q);
            }
        }
        let next = q
            .spare_batches
            .pop()
            .unwrap_or_else(|| Vec::with_capacity(BATCH));
        let full = std::mem::replace(&mut self.batch, next);
        let number = q.handed;
        q.handed += 1;
        q.waiting.push_back((number, full));
    }

    /// Hands over the last batch, formats alongside the writer what still waits, puts every
    /// table in place (flushed and renamed) and returns the decimated copies, or the first
    /// i/o error.
    pub fn finish(mut self) -> CliResult<(PlotSamples<N>, PlotEvents<N>, Bands)> {
        // The last batch in two halves, formatted side by side (the writer is idle then).
        if self.batch.len() >= BATCH / 4 {
            let second = self.batch.split_off(self.batch.len() / 2);
            self.hand_over();
            self.batch = second;
        }
        if !self.batch.is_empty() {
            self.hand_over();
        }
        let shared = Arc::clone(&self.shared);
        let sh = &*shared;
        let mut q = lock(&sh.queue);
        q.closed = true;
        sh.work.notify_one();
        loop {
            let (formatted, back) = sh.format_one(q);
            q = back;
            if formatted {
                continue;
            }
            if q.stop || (q.next == q.handed && !q.appending) {
                break;
            }
            // Waiting for a batch the writer formats or appends.
            q = sh.wait_for_append(self.writer.as_ref(), q);
        }
        let failed = q.failed.take();
        drop(q);
        let joined = self.writer.take().map(|w| w.join());
        if let Some(e) = failed {
            return Err(e);
        }
        if !matches!(joined, Some(Ok(()))) {
            return Err(CliError("the file writer stopped unexpectedly".into()));
        }
        match lock(&sh.tables).take() {
            Some(t) => t.finish()?,
            None => return Err(CliError("the file writer stopped unexpectedly".into())),
        }
        self.bands.close(self.last_t);
        Ok((self.plot_samples, self.plot_events, self.bands))
    }

    /// Stops the writer after a failed run, leaving the tables unfinished (`*.part`), so
    /// that no partial table sits in place as if it were a result.
    pub fn abandon(mut self) {
        {
            let mut q = lock(&self.shared.queue);
            q.stop = true;
            q.closed = true;
        }
        self.shared.work.notify_all();
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

impl<const N: usize> Observer<N> for RunWriter<N> {
    fn event(&mut self, e: &Event<N>) {
        let (t, y) = e.time_state();
        match e {
            Event::Maximum { .. } => self.push(Record::Maximum(t, y)),
            Event::Chatter {
                t_first,
                t_start,
                t_end,
                impacts,
                complete,
                error,
                ..
            } => {
                self.push(Record::Chatter(Box::new(ChatterRow {
                    t_first: *t_first,
                    t_start: *t_start,
                    t_end: *t_end,
                    impacts: *impacts,
                    complete: *complete,
                    error: *error,
                })));
                self.push(Record::Event(e.event_kind(), t, y));
            }
            _ => self.push(Record::Event(e.event_kind(), t, y)),
        }
        if self.keep_plots && !matches!(e, Event::Maximum { .. }) {
            self.plot_events.push((e.event_kind(), t, y));
            self.bands.observe(e);
            self.last_t = self.last_t.max(t);
        }
    }

    fn sample(&mut self, t: f64, y: &[f64; N]) {
        if self.shared.which.trajectory {
            self.push(Record::Sample(t, *y));
        }
        if self.keep_plots {
            self.plot_samples.push((t, *y));
            self.last_t = self.last_t.max(t);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::output::num;
    use std::fs;
    use std::path::Path;

    fn tables(dir: &Path, trajectory: bool, maxima: bool) -> RunTables {
        let head = ["kind", "t", "a", "b", "c"];
        RunTables {
            trajectory: trajectory
                .then(|| Table::create(&dir.join("trajectory.csv"), &head[1..]).unwrap()),
            events: Table::create(&dir.join("events.csv"), &head).unwrap(),
            maxima: maxima.then(|| Table::create(&dir.join("maxima.csv"), &head).unwrap()),
            chatter: Table::create(&dir.join("chatter.csv"), &["t_start", "t_end"]).unwrap(),
        }
    }

    fn fresh_dir(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("poppet-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn row(kind: Option<&str>, t: f64, y: &[f64; 3]) -> String {
        let mut f: Vec<String> = kind.map(str::to_string).into_iter().collect();
        f.extend(std::iter::once(t).chain(*y).map(num));
        f.join(",") + "\n"
    }

    #[test]
    fn rows_formatted_by_either_thread_land_in_the_order_the_run_made_them() {
        // Runs of several lengths: within one batch, a few batches, and more than the queue
        // holds (the run then formats the oldest itself), each with and without the
        // trajectory and the maxima.
        for (case, records) in [10usize, 3000, 3 * QUEUED * BATCH].into_iter().enumerate() {
            for (trajectory, maxima) in [(true, true), (false, true), (true, false)] {
                let dir = fresh_dir(&format!("writer-{case}-{trajectory}-{maxima}"));
                let mut w =
                    RunWriter::<3>::start(tables(&dir, trajectory, maxima), false, 8, 8).unwrap();
                let mut want_traj = String::from("t,a,b,c\n");
                let mut want_events = String::from("kind,t,a,b,c\n");
                let mut want_maxima = want_events.clone();
                for i in 0..records {
                    let t = i as f64 * 0.37;
                    let y = [(i as f64).sin(), 1.0 / (1.0 + i as f64), -(i as f64).sqrt()];
                    w.sample(t, &y);
                    if trajectory {
                        want_traj += &row(None, t, &y);
                    }
                    if i % 3 == 0 {
                        w.event(&Event::Graze { t, y });
                        want_events += &row(Some("graze"), t, &y);
                    }
                    if i % 7 == 0 {
                        w.event(&Event::Maximum { t, y });
                        if maxima {
                            want_maxima += &row(Some("maximum"), t, &y);
                        }
                    }
                }
                w.finish().unwrap();
                let read = |name: &str| fs::read_to_string(dir.join(name)).unwrap();
                assert!(
                    read("events.csv") == want_events,
                    "events, {records} records"
                );
                if trajectory {
                    assert!(read("trajectory.csv") == want_traj, "trajectory, {records}");
                }
                if maxima {
                    assert!(
                        read("maxima.csv") == want_maxima,
                        "maxima, {records} records"
                    );
                }
                assert_eq!(read("chatter.csv"), "t_start,t_end\n");
                let names: Vec<String> = fs::read_dir(&dir)
                    .unwrap()
                    .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                    .collect();
                assert!(names.iter().all(|n| !n.ends_with(".part")), "{names:?}");
                fs::remove_dir_all(&dir).unwrap();
            }
        }
    }

    /// A slow disk: the events table is a pipe that another thread drains 16 kB at a time
    /// with pauses, so formatted batches pile up for it and the run must wait.
    #[cfg(target_os = "linux")]
    #[test]
    fn rows_reach_a_slow_disk_whole_and_in_order() {
        use std::io::Read;
        let dir = fresh_dir("writer-slow-disk");
        let pipe = dir.join("events.csv.part");
        let c = std::ffi::CString::new(pipe.to_str().unwrap()).unwrap();
        // SAFETY: a valid NUL-terminated path and a mode; the call only creates the pipe.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let reader = std::thread::spawn(move || {
            let mut f = fs::File::open(&pipe).unwrap();
            let (mut got, mut buf) = (Vec::new(), vec![0u8; 16 << 10]);
            loop {
                let n = f.read(&mut buf).unwrap();
                if n == 0 {
                    return got;
                }
                got.extend_from_slice(&buf[..n]);
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
        });
        let mut w = RunWriter::<3>::start(tables(&dir, false, false), false, 8, 8).unwrap();
        let mut want = String::from("kind,t,a,b,c\n");
        for i in 0..4 * QUEUED * BATCH {
            let (t, y) = (i as f64 * 0.25, [i as f64, -1.0 / (1.0 + i as f64), 0.5]);
            w.event(&Event::Graze { t, y });
            want += &row(Some("graze"), t, &y);
        }
        w.finish().unwrap();
        let got = reader.join().unwrap();
        assert!(
            got == want.as_bytes(),
            "{} bytes against {}",
            got.len(),
            want.len()
        );
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_abandoned_run_leaves_no_table_in_place() {
        let dir = fresh_dir("writer-abandoned");
        let mut w = RunWriter::<3>::start(tables(&dir, true, true), false, 8, 8).unwrap();
        for i in 0..5 * BATCH {
            w.sample(i as f64, &[1.0, 2.0, 3.0]);
        }
        w.abandon();
        for name in ["trajectory.csv", "events.csv", "maxima.csv", "chatter.csv"] {
            assert!(!dir.join(name).exists(), "{name} is in place");
        }
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_record_of_a_three_dimensional_model_takes_forty_bytes() {
        assert_eq!(std::mem::size_of::<Record<3>>(), 40);
    }
}
