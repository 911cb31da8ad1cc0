//! One run of the valve, as a study: a start (the valve's default (0.1, 0, δ) unless given),
//! an end time and the simulator's options. `poppet simulate`, the explorer's simulation and
//! Python's `simulate` build this value and run it, each with its own observer of the records
//! (files, the page's samples, numpy columns), so they see the same events.

use crate::sim::{Event, Observer as Records, RunStats, SimOptions, Simulator, Stop};
use crate::study::{Observer, Study};
use crate::valve::Valve;
use crate::Error;
use serde::{Deserialize, Serialize};

/// The recipe of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationStudy {
    /// The start (`None`: the valve's default start).
    pub y0: Option<[f64; 3]>,
    /// End time.
    pub t_end: f64,
    /// Tolerances, chatter treatment, sampling and budgets.
    pub options: SimOptions,
}

impl SimulationStudy {
    /// The end time of a run when none is given (`poppet simulate`, Python's `simulate`).
    pub const DEFAULT_T_END: f64 = 100.0;

    /// A run to `t_end` from the valve's default start with the default options.
    pub fn new(t_end: f64) -> Self {
        SimulationStudy {
            y0: None,
            t_end,
            options: SimOptions::default(),
        }
    }

    /// The start of the run on `valve`.
    pub fn start(&self, valve: &Valve) -> [f64; 3] {
        self.y0.unwrap_or_else(|| valve.default_start())
    }

    /// Checks the options, the end time and the start on `valve`, before any work (for a
    /// caller that creates output first).
    pub fn validate(&self, valve: &Valve) -> Result<(), Error> {
        Simulator::new(valve, self.options)?.check_start(0.0, self.start(valve), self.t_end)
    }

    /// Runs on `valve`, every record handed to `records` as it happens (the simulator checks
    /// the options, the end time and the start first, as [`Self::validate`] does).
    pub fn run_into<O: Records<3>>(
        &self,
        valve: &Valve,
        records: &mut O,
    ) -> Result<RunStats<3>, Error> {
        Simulator::new(valve, self.options)?.run(0.0, self.start(valve), self.t_end, records)
    }
}

/// Keeps no record and hears the control's stop (asked every 256 steps).
struct Watched(crate::cont::Watch);

impl Records<3> for Watched {
    fn event(&mut self, _: &Event<3>) {}
    fn stop_requested(&self) -> bool {
        self.0.stopped()
    }
}

impl Study for SimulationStudy {
    type Model = Valve;
    type Output = RunStats<3>;
    const KIND: &'static str = "simulation";

    fn execute(&self, valve: &Valve, control: &dyn Observer) -> Result<RunStats<3>, Error> {
        self.run_into(valve, &mut Watched(control.watch()))
    }

    fn failures(out: &RunStats<3>) -> Vec<String> {
        match &out.stop {
            Stop::Failed(Error::Interrupted(_)) => Vec::new(),
            Stop::Failed(e) => vec![format!("the run stopped at t = {}: {e}", out.t_end)],
            _ => Vec::new(),
        }
    }

    fn interrupted(out: &RunStats<3>) -> bool {
        matches!(out.stop, Stop::Failed(Error::Interrupted(_)))
    }
}
