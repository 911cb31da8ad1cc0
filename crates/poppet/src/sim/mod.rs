//! The hybrid simulator: the one owner of event semantics.
//!
//! It integrates the free flow with [`crate::flow::Dop853`], scans every step that might touch
//! the seat on its dense output ([`contact`]), applies the impact law, sums chatter with the
//! local chatter map ([`chatter`]; a sequence that recurs is taken from the last one,
//! [`recurrence`]; its motion laid out for samples by [`sequence`]) or resolves it impact by impact, holds the system on the seat
//! while the seat force is negative and releases it when the force reaches zero. Everything it
//! does is reported as [`Event`] records and samples to an [`Observer`].

pub mod chatter;
pub mod contact;
pub mod events;
pub mod options;
pub mod recurrence;
pub mod sequence;
mod simulator;

pub use events::{Discard, Event, EventKind, Observer, Recorder};
pub use options::{ChatterMode, Sampling, SimOptions};
pub use sequence::ChatterSamples;
pub use simulator::{RunStats, Simulator, Stop};
