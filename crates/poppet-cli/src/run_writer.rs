//! The observer of `poppet simulate`: samples and events are gathered in batches of plain
//! numbers and formatted to CSV on a writer thread, so that on a machine with a second core
//! the files cost the run little more than the engine. Memory stays bounded: at most
//! [`IN_FLIGHT`] batches wait for the writer.

use crate::error::{CliError, CliResult};
use crate::output::{num, Decimated, Table};
use crate::placement;
use poppet::sim::{Event, EventKind, Observer};
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::thread::JoinHandle;

/// Records per batch handed to the writer (about 56 kB for a three-dimensional model, below
/// the allocator's threshold for mapping fresh pages).
const BATCH: usize = 1024;
/// Batches that may wait for the writer before the run waits for it.
pub const IN_FLIGHT: usize = 4;

/// Decimated trajectory samples kept for the figures.
pub type PlotSamples<const N: usize> = Decimated<(f64, [f64; N])>;
/// Decimated events (kind, time, state) kept for the figures.
pub type PlotEvents<const N: usize> = Decimated<(EventKind, f64, [f64; N])>;

/// One row of one of the run's tables, as numbers (40 bytes for a three-dimensional model:
/// the writer reads every byte the run wrote, from the other core).
#[derive(Debug, Clone, Copy)]
enum Record<const N: usize> {
    Sample(f64, [f64; N]),
    Event(EventKind, f64, [f64; N]),
    Maximum(f64, [f64; N]),
    Chatter {
        t_start: f64,
        t_end: f64,
        impacts: u64,
        complete: bool,
        error: f64,
    },
}

/// What the run hands to the writer.
enum Message<const N: usize> {
    /// Rows to write.
    Rows(Vec<Record<N>>),
    /// The run failed: stop, leaving the tables unfinished (as `*.part`).
    Abandon,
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

impl RunTables {
    fn write<const N: usize>(&mut self, r: &Record<N>) -> CliResult<()> {
        match r {
            Record::Sample(t, y) => match &mut self.trajectory {
                Some(tr) => tr.row_nums(None, *t, y),
                None => Ok(()),
            },
            Record::Event(kind, t, y) => self.events.row_nums(Some(kind.name()), *t, y),
            Record::Maximum(t, y) => match &mut self.maxima {
                Some(m) => m.row_nums(Some("maximum"), *t, y),
                None => Ok(()),
            },
            Record::Chatter {
                t_start,
                t_end,
                impacts,
                complete,
                error,
            } => self.chatter.row([
                num(*t_start),
                num(*t_end),
                impacts.to_string(),
                complete.to_string(),
                num(*error),
            ]),
        }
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

/// Sends `m`, yielding the core while the queue is full rather than sleeping until the writer
/// wakes the run: a thread woken by another is often moved to the waker's core, and the run
/// and the writer then share one core for a scheduler tick or more (see `placement`; the
/// writer, kept off the run's core, may sleep). `false` if the writer has hung up.
fn send_awake<T>(tx: &SyncSender<T>, mut m: T) -> bool {
    loop {
        match tx.try_send(m) {
            Ok(()) => return true,
            Err(TrySendError::Full(back)) => {
                m = back;
                std::thread::yield_now();
            }
            Err(TrySendError::Disconnected(_)) => return false,
        }
    }
}

/// Writes the batches it receives until the run hangs up, handing each emptied batch back;
/// after the first i/o error the rest is drained unwritten and that error is the result.
fn write_batches<const N: usize>(
    mut tables: RunTables,
    batches: Receiver<Message<N>>,
    spare: SyncSender<Vec<Record<N>>>,
) -> CliResult<()> {
    let mut failed = None;
    for m in batches {
        let Message::Rows(mut batch) = m else {
            return Ok(());
        };
        if failed.is_none() {
            for r in &batch {
                if let Err(e) = tables.write(r) {
                    failed = Some(e);
                    break;
                }
            }
        }
        batch.clear();
        let _ = spare.try_send(batch);
    }
    match failed {
        Some(e) => Err(e),
        None => tables.finish(),
    }
}

/// The observer of `poppet simulate`: streams samples and events to the CSV tables (on a
/// writer thread) and keeps bounded copies for the figures. An i/o error is reported by
/// [`RunWriter::finish`], after the run.
pub struct RunWriter<const N: usize> {
    batch: Vec<Record<N>>,
    to_writer: Option<SyncSender<Message<N>>>,
    spare: Receiver<Vec<Record<N>>>,
    writer: Option<JoinHandle<CliResult<()>>>,
    trajectory: bool,
    plot_samples: PlotSamples<N>,
    plot_events: PlotEvents<N>,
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
        let trajectory = tables.trajectory.is_some();
        let (to_writer, batches) = mpsc::sync_channel(IN_FLIGHT);
        let (give_back, spare) = mpsc::sync_channel(IN_FLIGHT + 1);
        let run_core = placement::current_core();
        let writer = std::thread::Builder::new()
            .name("csv-writer".into())
            .spawn(move || {
                // Off the run's core for the whole run (see `placement`): woken by the run, it
                // is not moved onto the run's core.
                let _away = run_core.and_then(placement::away_from);
                write_batches(tables, batches, give_back)
            })
            .map_err(|e| CliError(format!("cannot start the file writer: {e}")))?;
        Ok(RunWriter {
            batch: Vec::with_capacity(BATCH),
            to_writer: Some(to_writer),
            spare,
            writer: Some(writer),
            trajectory,
            plot_samples: Decimated::new(max_samples),
            plot_events: Decimated::new(max_events),
            keep_plots,
        })
    }

    fn push(&mut self, r: Record<N>) {
        self.batch.push(r);
        if self.batch.len() >= BATCH {
            self.hand_over();
        }
    }

    /// Sends the current batch to the writer (waiting while [`IN_FLIGHT`] batches queue)
    /// and continues in a recycled one.
    fn hand_over(&mut self) {
        let next = self
            .spare
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH));
        let full = std::mem::replace(&mut self.batch, next);
        if let Some(tx) = &self.to_writer {
            // A closed channel means the writer thread ended early (it panicked); `finish`
            // reports it.
            if !send_awake(tx, Message::Rows(full)) {
                self.to_writer = None;
            }
        }
    }

    /// Hands over the last batch, waits for the writer to finish every table (renaming them
    /// into place) and returns the decimated copies, or the first i/o error.
    pub fn finish(mut self) -> CliResult<(PlotSamples<N>, PlotEvents<N>)> {
        if !self.batch.is_empty() {
            self.hand_over();
        }
        self.to_writer = None;
        let done = match self.writer.take().map(|w| w.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) | None => Err(CliError("the file writer stopped unexpectedly".into())),
        };
        done.map(|_| (self.plot_samples, self.plot_events))
    }

    /// Stops the writer after a failed run, leaving the tables unfinished (`*.part`), so
    /// that no partial table sits in place as if it were a result.
    pub fn abandon(mut self) {
        if let Some(tx) = self.to_writer.take() {
            let _ = tx.send(Message::Abandon);
        }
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
                t_start,
                t_end,
                impacts,
                complete,
                error,
                ..
            } => {
                self.push(Record::Chatter {
                    t_start: *t_start,
                    t_end: *t_end,
                    impacts: *impacts,
                    complete: *complete,
                    error: *error,
                });
                self.push(Record::Event(e.event_kind(), t, y));
            }
            _ => self.push(Record::Event(e.event_kind(), t, y)),
        }
        if self.keep_plots && !matches!(e, Event::Maximum { .. }) {
            self.plot_events.push((e.event_kind(), t, y));
        }
    }

    fn sample(&mut self, t: f64, y: &[f64; N]) {
        if self.trajectory {
            self.push(Record::Sample(t, *y));
        }
        if self.keep_plots {
            self.plot_samples.push((t, *y));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_of_a_three_dimensional_model_takes_forty_bytes() {
        assert_eq!(std::mem::size_of::<Record<3>>(), 40);
    }
}
