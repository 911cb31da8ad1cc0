//! The grid executor: the cells of a grid (or of one shard of it) computed in parallel and
//! handed to a [`Sink`] the caller gives in ascending index order, whatever order they finish
//! in. Cells already done (a resumed run) are skipped; the observer's watch is checked before
//! every cell, so a deadline or a cancel ends the run after the cells under way, with what was
//! delivered kept and the stop marked in the [`GridOutcome`]. Every brute-force grid (maps,
//! charts, basins, sweeps of the check) runs through here; nothing reads its own output back.

use super::grid::Shard;
use crate::study::Observer;
use crate::Error;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Where the cells of a grid go, one at a time and in ascending index order (the CLI's CSV
/// files, the explorer's memory, Python's arrays).
pub trait Sink<C> {
    /// Takes the cell at `index`. An error ends the run (no further cell is started).
    fn put(&mut self, index: usize, cell: C) -> Result<(), Error>;
}

impl<C, F: FnMut(usize, C) -> Result<(), Error>> Sink<C> for F {
    fn put(&mut self, index: usize, cell: C) -> Result<(), Error> {
        self(index, cell)
    }
}

/// A sink that keeps every cell in memory, by index (`None` for cells not delivered).
#[derive(Debug)]
pub struct Collect<C>(pub Vec<Option<C>>);

impl<C> Collect<C> {
    /// Room for a grid of `len` cells.
    pub fn new(len: usize) -> Self {
        Collect((0..len).map(|_| None).collect())
    }
}

impl<C> Sink<C> for Collect<C> {
    fn put(&mut self, index: usize, cell: C) -> Result<(), Error> {
        match self.0.get_mut(index) {
            Some(slot) => {
                *slot = Some(cell);
                Ok(())
            }
            None => Err(Error::InvalidRequest(format!(
                "cell {index} is outside the grid of {} cells",
                self.0.len()
            ))),
        }
    }
}

/// Which cells of a grid a run computes.
#[derive(Debug, Clone, Copy)]
pub struct GridJob<'a> {
    /// Cells in the grid.
    pub len: usize,
    /// The shard computed.
    pub shard: Shard,
    /// Cells already done (skipped); `None`: none. Indexed like the grid.
    pub done: Option<&'a [bool]>,
}

impl GridJob<'_> {
    /// Every cell of a grid of `len`.
    pub fn all(len: usize) -> GridJob<'static> {
        GridJob {
            len,
            shard: Shard::ALL,
            done: None,
        }
    }

    fn wanted(&self, i: usize) -> bool {
        self.shard.contains(i)
            && !self
                .done
                .is_some_and(|d| d.get(i).copied().unwrap_or(false))
    }
}

/// What a grid run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct GridOutcome {
    /// Cells of the shard.
    pub total: usize,
    /// Cells of the shard that were already done before the run.
    pub resumed: usize,
    /// Cells computed and delivered by this run.
    pub computed: usize,
    /// Whether the observer stopped the run before every cell was delivered.
    pub interrupted: bool,
}

impl GridOutcome {
    /// Whether every cell of the shard is done.
    pub fn complete(&self) -> bool {
        self.resumed + self.computed == self.total
    }
}

/// Cells computed in parallel between two deliveries, per worker thread: large enough that
/// a slow cell rarely idles the others, small enough that a killed run loses little.
const CHUNK_PER_THREAD: usize = 32;

/// Runs `compute` on every wanted cell of `job` in parallel, handing each result to `sink`
/// in ascending index order, and reports `part`'s progress (cells done of the shard's) to
/// `obs` after each chunk. Stops between cells once `obs`'s watch says so.
pub fn run_grid<C: Send>(
    job: GridJob<'_>,
    compute: &(dyn Fn(usize) -> C + Sync),
    sink: &mut dyn Sink<C>,
    obs: &dyn Observer,
    part: &str,
) -> Result<GridOutcome, Error> {
    let watch = obs.watch();
    let total = (0..job.len).filter(|&i| job.shard.contains(i)).count();
    let todo: Vec<usize> = (0..job.len).filter(|&i| job.wanted(i)).collect();
    let resumed = total - todo.len();
    let chunk = CHUNK_PER_THREAD * rayon::current_num_threads().max(1);
    let mut out = GridOutcome {
        total,
        resumed,
        computed: 0,
        interrupted: false,
    };
    obs.progress(part, resumed, total);
    for ids in todo.chunks(chunk) {
        if watch.stopped() {
            out.interrupted = true;
            break;
        }
        let cells: Vec<Option<C>> = ids
            .par_iter()
            .map(|&i| (!watch.stopped()).then(|| compute(i)))
            .collect();
        for (&i, c) in ids.iter().zip(cells) {
            match c {
                Some(c) => {
                    sink.put(i, c)?;
                    out.computed += 1;
                }
                // Cells after the first one skipped are not delivered, so what was
                // delivered stays a run of the shard's cells in order.
                None => {
                    out.interrupted = true;
                    break;
                }
            }
        }
        obs.progress(part, resumed + out.computed, total);
        if out.interrupted {
            break;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::{Deadline, Quiet};
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    use std::sync::Arc;

    #[test]
    fn cells_reach_the_sink_in_order_once_each_for_every_shard_and_resume() {
        for len in [0usize, 1, 7, 64, 1000] {
            for count in [1usize, 2, 3, 7] {
                for part in 0..count {
                    let shard = Shard { part, count };
                    let done: Vec<bool> = (0..len).map(|i| i % 5 == 1).collect();
                    let mut seen = Vec::new();
                    let mut sink = |i: usize, c: usize| {
                        assert_eq!(c, i * i);
                        seen.push(i);
                        Ok(())
                    };
                    let job = GridJob {
                        len,
                        shard,
                        done: Some(&done),
                    };
                    let o = run_grid(job, &|i| i * i, &mut sink, &Quiet, "t").unwrap();
                    let want: Vec<usize> = (0..len)
                        .filter(|&i| shard.contains(i) && !done[i])
                        .collect();
                    assert_eq!(seen, want);
                    assert!(o.complete() && !o.interrupted);
                    assert_eq!(o.computed, want.len());
                }
            }
        }
    }

    #[test]
    fn a_cancel_ends_the_run_with_an_ordered_prefix_delivered() {
        let flag = Arc::new(AtomicBool::new(false));
        let started = AtomicUsize::new(0);
        let mut seen = Vec::new();
        let f = flag.clone();
        let compute = move |i: usize| {
            if started.fetch_add(1, Ordering::SeqCst) == 300 {
                f.store(true, Ordering::SeqCst);
            }
            i
        };
        let mut sink = |i: usize, _c: usize| {
            seen.push(i);
            Ok(())
        };
        let o = run_grid(
            GridJob::all(100_000),
            &compute,
            &mut sink,
            &Deadline::on(flag),
            "t",
        )
        .unwrap();
        assert!(o.interrupted && !o.complete());
        assert_eq!(seen, (0..seen.len()).collect::<Vec<_>>());
        assert!(seen.len() >= 300 && seen.len() < 100_000, "{}", seen.len());
        assert_eq!(o.computed, seen.len());
    }

    #[test]
    fn a_sink_error_ends_the_run() {
        let mut sink = |i: usize, _c: ()| {
            if i == 10 {
                Err(Error::InvalidRequest("full".into()))
            } else {
                Ok(())
            }
        };
        assert!(run_grid(GridJob::all(100), &|_| (), &mut sink, &Quiet, "t").is_err());
        let mut c = Collect::new(3);
        assert!(c.put(3, 1).is_err());
    }
}
