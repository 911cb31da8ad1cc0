//! The basin of complete chatter on the impact section: where a state just before an impact,
//! `(0, y2 < 0, y3)`, goes.
//!
//! During chatter the pressure grows at most at the rate `βq` (the outflow only lowers it), so
//! it cannot reach the opening pressure δ before `t* = (δ − y3)/(βq)`. The impacts accumulate
//! (complete chatter, then sticking) before `t*`, or the poppet lifts off with the rest of the
//! sequence unfinished (incomplete chatter). A state with `y3 >= δ` bounces off at once (no
//! chatter). For incomplete chatter the impacts are counted, those above δ included, until the
//! first maximum of the pressure after it has passed δ: every grazing contact with
//! `G = {y1 = 0, y2 = 0, y3 > δ}` happens while the pressure still rises above δ, so this count
//! changes by one across each pre-image of the grazing set.

use crate::sim::{Event, Observer, SimOptions, Simulator, Stop};
use crate::valve::Valve;
use crate::Error;
use serde::Serialize;

/// Where a state just before an impact goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fate {
    /// The impacts accumulate and the valve sticks, after `impacts` impacts (summed ones
    /// included).
    Complete {
        /// Impacts before sticking.
        impacts: u64,
    },
    /// The valve lifts off before the impacts accumulate, after `impacts` impacts.
    Incomplete {
        /// Impacts before lift-off.
        impacts: u64,
    },
    /// The state is at or above the opening pressure: it bounces off without chatter.
    NoChatter,
}

impl Fate {
    /// `complete`, `incomplete` or `none`.
    pub fn name(&self) -> &'static str {
        match self {
            Fate::Complete { .. } => "complete",
            Fate::Incomplete { .. } => "incomplete",
            Fate::NoChatter => "none",
        }
    }

    /// The impact count (0 for no chatter).
    pub fn impacts(&self) -> u64 {
        match *self {
            Fate::Complete { impacts } | Fate::Incomplete { impacts } => impacts,
            Fate::NoChatter => 0,
        }
    }
}

/// One cell of a basin picture on the impact section: its grid indices, its state just
/// before the impact, and where that state goes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BasinCell {
    /// Index along the y2 axis.
    pub i: usize,
    /// Index along the y3 axis.
    pub j: usize,
    /// Velocity just before the impact.
    pub y2: f64,
    /// Pressure.
    pub y3: f64,
    /// Where it goes.
    pub fate: Fate,
}

struct Watch {
    impacts: u64,
    stuck: Option<u64>,
    ended: Option<u64>,
    delta: f64,
    above: bool,
    last_y3: f64,
}

impl Observer<3> for Watch {
    fn event(&mut self, e: &Event<3>) {
        if self.stuck.is_some() || self.ended.is_some() {
            return;
        }
        match e {
            Event::Impact { .. } => self.impacts += 1,
            Event::Chatter { impacts, .. } => self.impacts += impacts,
            Event::Stick { .. } => self.stuck = Some(self.impacts),
            _ => {}
        }
    }

    fn sample(&mut self, _t: f64, y: &[f64; 3]) {
        if self.stuck.is_some() || self.ended.is_some() {
            return;
        }
        // The first pressure maximum after the pressure has passed δ ends the sequence.
        if self.above && y[2] < self.last_y3 {
            self.ended = Some(self.impacts);
        }
        self.above |= y[2] > self.delta;
        self.last_y3 = y[2];
    }

    /// The fate is known once the valve sticks or the sequence has ended: the rest of the run
    /// (up to 10⁴ time units of sticking where the flow is near zero) is not needed.
    fn stop_requested(&self) -> bool {
        self.stuck.is_some() || self.ended.is_some()
    }
}

/// The fate of the state `(0, y2, y3)` just before an impact (`y2 < 0`), with tolerance `tol`.
pub fn fate(valve: &Valve, y2: f64, y3: f64, tol: f64) -> Result<Fate, Error> {
    let p = valve.p;
    if !(y2 < 0.0 && y3 > 0.0 && y2.is_finite() && y3.is_finite()) {
        return Err(Error::InvalidState(format!(
            "({y2}, {y3}) is not a state just before an impact"
        )));
    }
    if y3 >= p.delta {
        return Ok(Fate::NoChatter);
    }
    let mut o = SimOptions::at_tolerance(tol);
    o.max_events = 1_000_000;
    o.maxima = false;
    // Steps of at most 0.01 so the pressure maximum is seen to that resolution.
    o.sampling = crate::sim::Sampling::Steps;
    // The watch reads the pressure between sequences, not the bounces inside one (drawing
    // them cost the geometry section a third of its time).
    o.chatter_samples = crate::sim::ChatterSamples::Seat;
    o.stepper.max_step = 0.01;
    let sim = Simulator::new(valve, o)?;
    let t_star = if p.q > 0.0 {
        (p.delta - y3) / (p.beta * p.q)
    } else {
        f64::INFINITY
    };
    // Long enough to pass the pressure maximum after t*, bounded for q -> 0.
    let t_end = (2.0 * t_star + 10.0).min(1e4);
    let mut w = Watch {
        impacts: 0,
        stuck: None,
        ended: None,
        delta: p.delta,
        above: false,
        last_y3: y3,
    };
    // A run that failed part-way is an error, but for the stop the watch asked for.
    if let Stop::Failed(e) = sim.run(0.0, [0.0, y2, y3], t_end, &mut w)?.stop {
        if !(matches!(e, Error::Interrupted(_)) && w.stop_requested()) {
            return Err(e);
        }
    }
    Ok(match (w.stuck, w.ended) {
        (Some(n), _) => Fate::Complete { impacts: n },
        (None, Some(n)) => Fate::Incomplete { impacts: n },
        (None, None) => Fate::Incomplete { impacts: w.impacts },
    })
}
