//! Typed records of what a hybrid run did, and the [`Observer`] that receives them as they
//! happen (so long runs stream instead of holding their history).

use serde::Serialize;

/// One event of a hybrid run. States are full model states.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Event<const N: usize> {
    /// An impact: `before` is the state on the seat just before the law, `after` just after.
    Impact {
        /// Time of the impact.
        t: f64,
        /// State just before the impact law.
        #[serde(with = "arr")]
        before: [f64; N],
        /// State just after.
        #[serde(with = "arr")]
        after: [f64; N],
    },
    /// A grazing contact: the seat is reached with (near) zero velocity where the seat force
    /// pushes the system away, so it leaves at once.
    Graze {
        /// Time of contact.
        t: f64,
        /// State at contact.
        #[serde(with = "arr")]
        y: [f64; N],
    },
    /// A chatter sequence summed by the local chatter map.
    Chatter {
        /// Time of the contact from which the sequence was summed (its impacts solved
        /// individually from the series lie between it and `t_start`): where the sequence
        /// starts in a figure.
        t_first: f64,
        /// Time of the impact from which the cubic map summed.
        t_start: f64,
        /// End of the sequence: the accumulation time (complete chatter) or the time of the
        /// last summed impact (incomplete: the flight after it is integrated).
        t_end: f64,
        /// State at `t_end` (after the impact law for incomplete chatter).
        #[serde(with = "arr")]
        y: [f64; N],
        /// Number of impacts summed (the geometric tail beyond them is added in closed form).
        impacts: u64,
        /// Whether the impacts accumulated (complete chatter, sticking follows).
        complete: bool,
        /// Estimated error of `t_end` from the summing alone: the series flights, the cubic
        /// map and its tail, and for a sequence taken from an earlier one its linearisation.
        /// The integration of the flights before the sequence adds the stepper's global error,
        /// which this does not include (a run at a tighter tolerance measures it).
        error: f64,
    },
    /// Start of a sticking phase: the system is held on the seat.
    Stick {
        /// Time sticking starts.
        t: f64,
        /// State (position and velocity zero).
        #[serde(with = "arr")]
        y: [f64; N],
        /// Estimated error of `t` from the summing or the unresolved tail alone (as for
        /// [`Event::Chatter`]'s: not the integration of the flights before it), or zero.
        error: f64,
    },
    /// End of a sticking phase: the seat force reaches zero and the system lifts off.
    Release {
        /// Time of release.
        t: f64,
        /// State at release.
        #[serde(with = "arr")]
        y: [f64; N],
    },
    /// A local maximum of the position coordinate in flight (a Poincaré section crossing
    /// `y[VEL] = 0` downwards).
    Maximum {
        /// Time of the maximum.
        t: f64,
        /// State there.
        #[serde(with = "arr")]
        y: [f64; N],
    },
}

/// The kind of an [`Event`] without its data (one byte, for compact records of events).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EventKind {
    /// [`Event::Impact`].
    Impact,
    /// [`Event::Graze`].
    Graze,
    /// [`Event::Chatter`].
    Chatter,
    /// [`Event::Stick`].
    Stick,
    /// [`Event::Release`].
    Release,
    /// [`Event::Maximum`].
    Maximum,
}

impl EventKind {
    /// Short lower-case name (`impact`, `graze`, `chatter`, `stick`, `release`, `maximum`),
    /// as written in `events.csv`.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Impact => "impact",
            EventKind::Graze => "graze",
            EventKind::Chatter => "chatter",
            EventKind::Stick => "stick",
            EventKind::Release => "release",
            EventKind::Maximum => "maximum",
        }
    }
}

impl<const N: usize> Event<N> {
    /// The kind of the event.
    pub fn event_kind(&self) -> EventKind {
        match self {
            Event::Impact { .. } => EventKind::Impact,
            Event::Graze { .. } => EventKind::Graze,
            Event::Chatter { .. } => EventKind::Chatter,
            Event::Stick { .. } => EventKind::Stick,
            Event::Release { .. } => EventKind::Release,
            Event::Maximum { .. } => EventKind::Maximum,
        }
    }

    /// Short lower-case name of the kind (`impact`, `graze`, `chatter`, `stick`, `release`,
    /// `maximum`), as written in `events.csv`.
    pub fn kind(&self) -> &'static str {
        self.event_kind().name()
    }

    /// The time and state that represent the event in a table (for an impact, the state just
    /// before the law; for chatter, its end).
    pub fn time_state(&self) -> (f64, [f64; N]) {
        match *self {
            Event::Impact { t, before, .. } => (t, before),
            Event::Graze { t, y } | Event::Release { t, y } | Event::Maximum { t, y } => (t, y),
            Event::Stick { t, y, .. } => (t, y),
            Event::Chatter { t_end, y, .. } => (t_end, y),
        }
    }
}

/// Receives the records of a run as they happen. Every method has an empty default.
pub trait Observer<const N: usize> {
    /// An event occurred.
    fn event(&mut self, _e: &Event<N>) {}
    /// A sample of the trajectory (at requested times, or at step ends and events).
    fn sample(&mut self, _t: f64, _y: &[f64; N]) {}
    /// Asked every 256 steps (of flight or of sticking): `true` ends the run with
    /// [`crate::Error::Interrupted`] (everything up to then reported), so a caller can cancel
    /// a long run.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// An observer that ignores everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct Discard;

impl<const N: usize> Observer<N> for Discard {}

/// An observer that keeps everything in memory (for tests and small runs).
#[derive(Debug, Clone, Default)]
pub struct Recorder<const N: usize> {
    /// Events in order.
    pub events: Vec<Event<N>>,
    /// Samples in order.
    pub samples: Vec<(f64, [f64; N])>,
}

impl<const N: usize> Observer<N> for Recorder<N> {
    fn event(&mut self, e: &Event<N>) {
        self.events.push(*e);
    }
    fn sample(&mut self, t: f64, y: &[f64; N]) {
        self.samples.push((t, *y));
    }
}

impl<const N: usize> Recorder<N> {
    /// The impacts, as (time, state before).
    pub fn impacts(&self) -> Vec<(f64, [f64; N])> {
        self.events
            .iter()
            .filter_map(|e| match e {
                Event::Impact { t, before, .. } => Some((*t, *before)),
                _ => None,
            })
            .collect()
    }

    /// Events of one kind (see [`Event::kind`]).
    pub fn of_kind(&self, kind: &str) -> Vec<Event<N>> {
        self.events
            .iter()
            .filter(|e| e.kind() == kind)
            .copied()
            .collect()
    }
}

/// Serde support for const-generic arrays (serde implements arrays only up to 32 by value).
mod arr {
    use serde::ser::{SerializeTuple, Serializer};

    pub fn serialize<S: Serializer, const N: usize>(a: &[f64; N], s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(N)?;
        for v in a {
            t.serialize_element(v)?;
        }
        t.end()
    }
}
