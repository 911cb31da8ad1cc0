//! The library's error type: every fallible public call returns [`Error`].

use thiserror::Error as ThisError;

/// Errors of the poppet library. Messages are one line and name the offending quantity.
#[derive(Debug, Clone, PartialEq, ThisError)]
pub enum Error {
    /// A model parameter is out of its valid range or not finite.
    #[error("invalid parameter {name} = {}: {reason}", num(.value))]
    InvalidParameter {
        /// Parameter name as used on the command line.
        name: String,
        /// The rejected value.
        value: f64,
        /// What the valid range is.
        reason: String,
    },
    /// A parameter name that the model does not have.
    #[error("unknown parameter '{name}' (known: {known})")]
    UnknownParameter {
        /// The name asked for.
        name: String,
        /// Comma-separated list of the model's parameter names.
        known: String,
    },
    /// A physical quantity with a missing or wrong unit, or a physical valve that cannot exist.
    #[error("{0}")]
    Units(String),
    /// A request naming something that does not exist (an unknown event or option).
    #[error("{0}")]
    InvalidRequest(String),
    /// An initial state outside the physical region.
    #[error("invalid initial state: {0}")]
    InvalidState(String),
    /// A tolerance, time span or other setting outside its valid range.
    #[error("invalid setting {name} = {}: {reason}", num(.value))]
    InvalidSetting {
        /// Setting name.
        name: String,
        /// The rejected value.
        value: f64,
        /// What the valid range is.
        reason: String,
    },
    /// An analysis found no solution of the kind asked for (no periodic orbit, Newton failed).
    #[error("{0}")]
    NoSolution(String),
    /// An iterative method (Newton's corrector, a refinement) did not converge: the input was
    /// valid, the computation failed.
    #[error("{0}")]
    NoConvergence(String),
    /// The run hit its step budget before reaching the end time.
    #[error("step budget of {budget} steps exhausted at t = {t}")]
    StepBudget {
        /// The budget.
        budget: u64,
        /// Time reached.
        t: f64,
    },
    /// The run hit its event budget before reaching the end time.
    #[error("event budget of {budget} events exhausted at t = {t}")]
    EventBudget {
        /// The budget.
        budget: u64,
        /// Time reached.
        t: f64,
    },
    /// The computation was stopped by its caller (a cancellation) before it finished: where
    /// (`at t = 12.5`, `at q = 3`).
    #[error("interrupted {0}")]
    Interrupted(String),
    /// A result could not be handed on: the sink a caller gave (a file being written, say)
    /// refused it.
    #[error("{0}")]
    Output(String),
    /// The step size fell below the smallest allowed value.
    #[error("step size underflow at t = {t} (h = {h:e}): the solution left the model's domain or is too stiff")]
    StepSizeUnderflow {
        /// Time reached.
        t: f64,
        /// The step size that was too small.
        h: f64,
    },
}

/// A number as a message shows it: plain for ordinary magnitudes, in exponent form for very
/// large or very small ones (so `1e308` is not printed with 309 digits).
fn num(v: &f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e7).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl Error {
    /// Whether the error is the input's fault (bad parameter, setting, state, unit) rather
    /// than a valid computation that failed (no solution, no convergence, a budget).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Error::InvalidParameter { .. }
                | Error::UnknownParameter { .. }
                | Error::Units(_)
                | Error::InvalidState(_)
                | Error::InvalidRequest(_)
                | Error::InvalidSetting { .. }
        )
    }

    /// Shorthand for an [`Error::InvalidSetting`].
    pub fn setting(name: &str, value: f64, reason: &str) -> Self {
        Error::InvalidSetting {
            name: name.to_string(),
            value,
            reason: reason.to_string(),
        }
    }

    /// Shorthand for an [`Error::InvalidParameter`].
    pub fn parameter(name: &str, value: f64, reason: &str) -> Self {
        Error::InvalidParameter {
            name: name.to_string(),
            value,
            reason: reason.to_string(),
        }
    }
}
