//! The one envelope a study's run returns, whichever door asked: the study itself (readable
//! back, so its JSON reruns to the same result), the library's version, the model's
//! parameters, what could not be computed, why the run ended, its wall time, and the output.
//! The [`Study`] trait gives every study this `run`, on its model under one control (the
//! [`Observer`]: progress, a deadline, cancellation).

use super::Observer;
use crate::Error;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Why a study's run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// Every part was tried (some may be failures).
    Finished,
    /// The control stopped it (a deadline, a cancel): the output is partial.
    Interrupted,
}

/// What a model tells a report about itself.
pub trait Described {
    /// The model's parameters by name.
    fn described(&self) -> Vec<(String, f64)>;
}

impl<M: crate::model::Parameters> Described for M {
    fn described(&self) -> Vec<(String, f64)> {
        self.param_list()
            .into_iter()
            .map(|(n, v)| (n.to_string(), v))
            .collect()
    }
}

/// A study's result with everything needed to read, trust and rerun it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report<S, O> {
    /// Which study (`chart`, `diagram`, `branch`, ...).
    pub kind: &'static str,
    /// The study as run.
    pub study: S,
    /// poppet's version.
    pub poppet_version: &'static str,
    /// The model's parameters.
    pub parameters: Vec<(String, f64)>,
    /// What could not be computed, one line each (empty: everything was).
    pub failures: Vec<String>,
    /// Why the run ended.
    pub stop: StopReason,
    /// Wall time, seconds.
    pub wall_s: f64,
    /// The result.
    pub output: O,
}

/// An analysis a user names, as a value that serialises and reads back.
pub trait Study: Clone + Serialize + DeserializeOwned {
    /// What it runs on.
    type Model: Described + ?Sized;
    /// What it computes.
    type Output: Serialize;
    /// Its name in reports.
    const KIND: &'static str;

    /// Computes the output on `model`, reporting to and stopped by `control`.
    fn execute(&self, model: &Self::Model, control: &dyn Observer) -> Result<Self::Output, Error>;

    /// The parts of `output` that could not be computed.
    fn failures(_output: &Self::Output) -> Vec<String> {
        Vec::new()
    }

    /// Whether `output` is partial because the control stopped the run.
    fn interrupted(_output: &Self::Output) -> bool {
        false
    }

    /// Runs the study: its output in the report envelope.
    fn run(
        &self,
        model: &Self::Model,
        control: &dyn Observer,
    ) -> Result<Report<Self, Self::Output>, Error> {
        let clock = Instant::now();
        let output = self.execute(model, control)?;
        let stop = if Self::interrupted(&output) {
            StopReason::Interrupted
        } else {
            StopReason::Finished
        };
        Ok(Report {
            kind: Self::KIND,
            study: self.clone(),
            poppet_version: env!("CARGO_PKG_VERSION"),
            parameters: model.described(),
            failures: Self::failures(&output),
            stop,
            wall_s: clock.elapsed().as_secs_f64(),
            output,
        })
    }
}
