//! The run loop of the hybrid simulator: flight, contact, chatter, sticking and release.

use super::chatter::{self, Outcome, SeriesMemory};
use super::contact;
use super::events::{Event, Observer};
use super::options::{ChatterMode, Sampling, SimOptions};
use super::recurrence::Recurrence;
use super::sequence::{self, Piece};
use crate::flow::{Dop853, FlightStepper, FreeFlight, Interpolant};
use crate::model::{AtStop, Frame, ImpactingSystem};
use crate::Error;
use serde::Serialize;

/// Points along each step of a flight inside summed chatter for the step samplings (the
/// bounce's rise, top and fall at least).
const FLIGHT_POINTS: u32 = 4;

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stop {
    /// The end time was reached.
    Completed,
    /// The flight settled on an equilibrium, or the system came to rest on a stop other than
    /// the seat (a pseudo-equilibrium), before the end time (see `SimOptions::settle_tol`);
    /// the state at `t_end` of the statistics is that rest state to the tolerance.
    Settled,
    /// The run failed part-way (budget, step-size underflow); everything up to `t_end` in the
    /// statistics was reported to the observer.
    Failed(#[serde(serialize_with = "as_string")] Error),
}

fn as_string<S: serde::Serializer>(e: &Error, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&e.to_string())
}

/// Counters and the final state of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunStats<const N: usize> {
    /// How the run ended.
    pub stop: Stop,
    /// Time reached.
    pub t_end: f64,
    /// State reached.
    #[serde(serialize_with = "state")]
    pub y_end: [f64; N],
    /// Vector-field evaluations by the integrators (free flight and held phases; a Taylor
    /// step's series counts as one) and after each impact. The chatter map's own few per
    /// sequence are not counted, nor those only for samples (the dense outputs of steps that
    /// needed none, the flights of summed chatter drawn): the count does not depend on the
    /// sampling.
    pub nfev: u64,
    /// Accepted steps (flights and sticking phases).
    pub steps: u64,
    /// Of those, flight steps taken by the Taylor stepper (see
    /// [`SimOptions::flights`](super::SimOptions::flights)).
    pub series_steps: u64,
    /// Rejected trial steps.
    pub rejected: u64,
    /// Impacts resolved by the integrator.
    pub impacts: u64,
    /// Impacts summed by the chatter map.
    pub impacts_summed: u64,
    /// Grazing contacts.
    pub grazes: u64,
    /// Chatter sequences summed.
    pub chatters: u64,
    /// Sticking phases.
    pub sticks: u64,
    /// Releases.
    pub releases: u64,
    /// Position maxima.
    pub maxima: u64,
    /// Largest error estimate of a chatter accumulation or sticking time.
    pub max_chatter_error: f64,
    /// Chatter sequences taken from an earlier, nearby one instead of being summed again
    /// (see [`SimOptions::reuse_chatter`](super::SimOptions::reuse_chatter)).
    pub chatters_reused: u64,
}

fn state<S: serde::Serializer, const N: usize>(a: &[f64; N], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(N))?;
    for v in a {
        seq.serialize_element(v)?;
    }
    seq.end()
}

/// The hybrid simulator for one model and one set of options.
#[derive(Debug, Clone)]
pub struct Simulator<'m, M> {
    model: &'m M,
    opts: SimOptions,
}

enum Phase {
    /// In flight, departing from the stop named (right after an impact or a release) or not.
    Flight { departing: Option<usize> },
    /// Held on the stop named.
    Stuck(usize),
    /// Resting on the stop named at a zero force that a flight leaving it could not
    /// overcome (zero within rounding, not growing): held until the force is positive, so
    /// that the run moves on in time instead of leaving and touching at the same instant.
    Resting(usize),
}

struct Run<'a, 'm, M, O, const N: usize> {
    sim: &'a Simulator<'m, M>,
    obs: &'a mut O,
    stats: RunStats<N>,
    t: f64,
    y: [f64; N],
    t_end: f64,
    h: f64,
    next_sample: f64,
    events: u64,
    series: chatter::SeriesMemory,
    recurrence: Recurrence<N>,
    /// The chatter memories of the stops beyond the seat (stop `k` at `k - 1`).
    others: Vec<(chatter::SeriesMemory, Recurrence<N>)>,
    /// Evaluations spent on dense outputs only for samples (taken off the run's count).
    drawing_nfev: u64,
    /// Impacts of the chatter sequence being summed, before they are reported.
    pending: Vec<(f64, [f64; N], [f64; N])>,
    settled: bool,
}

impl<'m, M> Simulator<'m, M> {
    /// A simulator for `model` with validated options.
    pub fn new(model: &'m M, opts: SimOptions) -> Result<Self, Error> {
        opts.validate()?;
        Ok(Simulator { model, opts })
    }

    /// The options in force.
    pub fn options(&self) -> &SimOptions {
        &self.opts
    }
}

impl<'m, M> Simulator<'m, M> {
    /// Checks a run's start and end before any work: finite times with `t_end` after `t0`, no
    /// more samples than the step budget, a finite initial state within the model's range and
    /// domain, not below the seat.
    pub fn check_start<const N: usize>(
        &self,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
    ) -> Result<(), Error>
    where
        M: ImpactingSystem<N>,
    {
        if !t0.is_finite() {
            return Err(Error::setting("t0", t0, "must be finite"));
        }
        if !(t_end.is_finite() && t_end > t0) {
            return Err(Error::setting(
                "t_end",
                t_end,
                "must be finite and after the start time",
            ));
        }
        if let Sampling::Every(dt) = self.opts.sampling {
            // As many samples as steps at most: the output is bounded as a run by steps is.
            let samples = (t_end - t0) / dt;
            if samples > self.opts.max_steps as f64 {
                return Err(Error::setting(
                    "dt",
                    dt,
                    &format!(
                        "gives {samples:.3e} samples, more than the step budget of {}: take a \
                         larger dt (or a larger max_steps)",
                        self.opts.max_steps
                    ),
                ));
            }
        }
        if !y0.iter().all(|v| v.is_finite()) {
            return Err(Error::InvalidState(format!("{y0:?} is not finite")));
        }
        let bound = self.model.state_bound();
        if let Some((i, v)) = y0.iter().enumerate().find(|(_, v)| v.abs() > bound) {
            return Err(Error::InvalidState(format!(
                "{} = {v:e} is beyond the model's range of states (|y| <= {bound:e})",
                self.model.state_names()[i]
            )));
        }
        if y0[M::POS] < 0.0 {
            return Err(Error::InvalidState(format!(
                "{} = {} is below the seat",
                self.model.state_names()[M::POS],
                y0[M::POS]
            )));
        }
        for k in 1..self.model.stops() {
            let b = self.model.stop_bound(k);
            if b.frame().gap(y0[M::POS]) < 0.0 {
                return Err(Error::InvalidState(format!(
                    "{} = {} is beyond stop {k} ({} = {})",
                    self.model.state_names()[M::POS],
                    y0[M::POS],
                    self.model.state_names()[M::POS],
                    b.value()
                )));
            }
        }
        if !self.model.in_domain(&y0) {
            return Err(Error::InvalidState(format!(
                "{y0:?} is outside the model's domain"
            )));
        }
        Ok(())
    }

    /// Runs from `(t0, y0)` to `t_end`, reporting to `obs`. Invalid input is an `Err`; a run
    /// that fails part-way returns its statistics with [`Stop::Failed`].
    pub fn run<const N: usize, O: Observer<N>>(
        &self,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        obs: &mut O,
    ) -> Result<RunStats<N>, Error>
    where
        M: ImpactingSystem<N>,
    {
        self.check_start(t0, y0, t_end)?;
        let mut run = Run {
            sim: self,
            obs,
            stats: RunStats {
                stop: Stop::Completed,
                t_end: t0,
                y_end: y0,
                nfev: 0,
                steps: 0,
                series_steps: 0,
                rejected: 0,
                impacts: 0,
                impacts_summed: 0,
                grazes: 0,
                chatters: 0,
                sticks: 0,
                releases: 0,
                maxima: 0,
                max_chatter_error: 0.0,
                chatters_reused: 0,
            },
            t: t0,
            y: y0,
            t_end,
            h: 0.0,
            next_sample: t0,
            events: 0,
            series: chatter::SeriesMemory::default(),
            recurrence: Recurrence::default(),
            others: Vec::new(),
            pending: Vec::new(),
            drawing_nfev: 0,
            settled: false,
        };
        if let Err(e) = run.go() {
            run.stats.stop = Stop::Failed(e);
        } else if run.settled {
            run.stats.stop = Stop::Settled;
        }
        run.stats.t_end = run.t;
        run.stats.y_end = run.y;
        run.stats.chatters_reused = run.recurrence.reused;
        run.stats.nfev = run.stats.nfev.saturating_sub(run.drawing_nfev);
        Ok(run.stats)
    }
}

impl<M: ImpactingSystem<N>, O: Observer<N>, const N: usize> Run<'_, '_, M, O, N> {
    fn emit(&mut self, e: Event<N>) -> Result<(), Error> {
        self.events += 1;
        match e {
            Event::Impact { .. } => self.stats.impacts += 1,
            Event::Graze { .. } => self.stats.grazes += 1,
            Event::Chatter { impacts, error, .. } => {
                self.stats.chatters += 1;
                self.stats.impacts_summed += impacts;
                self.stats.max_chatter_error = self.stats.max_chatter_error.max(error);
            }
            Event::Stick { error, .. } => {
                self.stats.sticks += 1;
                self.stats.max_chatter_error = self.stats.max_chatter_error.max(error);
            }
            Event::Release { .. } => self.stats.releases += 1,
            Event::Maximum { .. } => self.stats.maxima += 1,
        }
        self.obs.event(&e);
        if self.events >= self.sim.opts.max_events {
            return Err(Error::EventBudget {
                budget: self.sim.opts.max_events,
                t: self.t,
            });
        }
        Ok(())
    }

    /// Samples in `(.., t_hi]` from a dense output in the coordinates of `frame` (the seat's
    /// frame for a flight): the uniform grid's, or the points inside the step of
    /// [`Sampling::Dense`] before `t_hi`.
    fn samples_dense<D: Interpolant<[f64; N]>>(&mut self, frame: Frame, dense: &D, t_hi: f64) {
        match self.sim.opts.sampling {
            Sampling::Every(_) => self.samples_dense_at(frame, dense, t_hi, 1),
            Sampling::Dense(n) => self.samples_dense_at(frame, dense, t_hi, n),
            Sampling::None | Sampling::Steps => {}
        }
    }

    /// [`Self::samples_dense`] with `n` points per step for the step samplings.
    fn samples_dense_at<D: Interpolant<[f64; N]>>(
        &mut self,
        frame: Frame,
        dense: &D,
        t_hi: f64,
        n: u32,
    ) {
        let at = |th: f64| {
            let mut z = dense.eval(th);
            // A flight touches its stop at most (the dense output may dip by its error).
            if z[M::POS] < 0.0 {
                z[M::POS] = 0.0;
            }
            // The seat's frame is the identity (kept exact for a position of -0).
            if frame == Frame::SEAT {
                z
            } else {
                frame.from(&z, M::POS, M::VEL)
            }
        };
        match self.sim.opts.sampling {
            Sampling::Every(dt) => {
                while self.next_sample <= t_hi {
                    let y = at(dense.theta(self.next_sample));
                    self.obs.sample(self.next_sample, &y);
                    self.advance_sample(dt);
                }
            }
            Sampling::Dense(_) | Sampling::Steps => {
                for j in 1..n {
                    let th = j as f64 / n as f64;
                    let t = dense.time(th);
                    if t >= t_hi {
                        break;
                    }
                    self.obs.sample(t, &at(th));
                }
            }
            Sampling::None => {}
        }
    }

    /// Whether the uniform grid (step `dt`) still owes its sample at t_end: the last sample
    /// emitted lies before it.
    fn owes_end_sample(&self, dt: f64) -> bool {
        self.t_end - (self.next_sample - dt) > 1e-9 * dt
    }

    fn advance_sample(&mut self, dt: f64) {
        let k = ((self.next_sample - self.stats.t_end) / dt).round() + 1.0;
        self.next_sample = self.stats.t_end + k * dt;
    }

    /// A sample at a point of the run (step ends, both sides of events) in step mode.
    /// Counts an accepted step against the step budget, and every 256 steps asks the observer
    /// whether to stop (flights and sticking alike).
    fn count_step(&mut self) -> Result<(), Error> {
        self.stats.steps += 1;
        let budget = self.sim.opts.max_steps;
        if self.stats.steps >= budget {
            return Err(Error::StepBudget { budget, t: self.t });
        }
        if self.stats.steps.is_multiple_of(256) && self.obs.stop_requested() {
            return Err(Error::Interrupted(format!("at t = {}", self.t)));
        }
        Ok(())
    }

    fn sample_point(&mut self, t: f64, y: &[f64; N]) {
        if matches!(self.sim.opts.sampling, Sampling::Steps | Sampling::Dense(_)) {
            self.obs.sample(t, y);
        }
    }

    fn go(&mut self) -> Result<(), Error> {
        // t_end of the stats holds t0 during the run (sample grid origin).
        if self.sim.opts.sampling != Sampling::None {
            let (t, y) = (self.t, self.y);
            self.obs.sample(t, &y);
            if let Sampling::Every(dt) = self.sim.opts.sampling {
                self.advance_sample(dt);
            }
        }
        let vel = M::VEL;
        let model = self.sim.model;
        let mut phase = match model.stop_of(&self.y) {
            Some(k) => {
                let frame = model.stop_bound(k).frame();
                let z_vel = frame.sign * self.y[vel];
                if z_vel < 0.0 {
                    let yc = self.y;
                    self.contact(k, self.t, yc)?
                } else if z_vel == 0.0 && model.stop_force(k, &self.y) < 0.0 {
                    let (t, y) = (self.t, self.y);
                    self.emit(Event::Stick { t, y, error: 0.0 })?;
                    Phase::Stuck(k)
                } else {
                    Phase::Flight { departing: Some(k) }
                }
            }
            None => Phase::Flight { departing: None },
        };
        while self.t < self.t_end && !self.settled {
            phase = match phase {
                Phase::Flight { departing } => self.flight(departing)?,
                Phase::Stuck(k) => self.stuck(k, false)?,
                Phase::Resting(k) => self.stuck(k, true)?,
            };
        }
        // Uniform samples end with one at t_end itself (the grid rarely lands on it exactly).
        if let Sampling::Every(dt) = self.sim.opts.sampling {
            if !self.settled && self.t >= self.t_end && self.owes_end_sample(dt) {
                let (t, y) = (self.t_end, self.y);
                self.obs.sample(t, &y);
                self.next_sample = t + dt;
            }
        }
        Ok(())
    }

    /// Integrates free flight until the next contact with a stop (handled) or the end time.
    /// `departing` names the stop the flight leaves from, if any.
    fn flight(&mut self, mut departing: Option<usize>) -> Result<Phase, Error> {
        let model = self.sim.model;
        let opts = self.sim.opts;
        let (pos, vel) = (M::POS, M::VEL);
        let stops = model.stops();
        let f = FreeFlight(model);
        let mut st = FlightStepper::<N>::new(opts.stepper, opts.flights);
        let mut fy = model.rhs(&self.y);
        st.dop.nfev += 1;
        if self.h.is_nan() || self.h <= 0.0 {
            self.h = st.dop.initial_step(&f, &self.y, &fy);
        }
        let result = loop {
            if self.t >= self.t_end {
                break Ok(Phase::Flight { departing });
            }
            let step = match st.advance(&f, self.t, &self.y, &fy, self.h, self.t_end) {
                Ok(s) => s,
                Err(e) => break Err(e),
            };
            if let Err(e) = self.count_step() {
                break Err(e);
            }
            let (v0, v1) = (step.y0[vel], step.y1[vel]);
            let h = step.h;
            let seat_departing = departing == Some(0);
            // A Taylor step bounds its own acceleration; a DOP853 step estimates it from its
            // ends.
            let bound = st
                .series_bound(&step, pos)
                .unwrap_or_else(|| contact::acceleration_estimate(&step, vel));
            // A step departing from a stop is tested from the stop (leaving it is no contact).
            let touch = |frame: Frame, from_it: bool| {
                if from_it {
                    contact::may_touch_departing(&step, pos, vel, frame, bound)
                } else {
                    contact::may_touch_within(&step, pos, vel, frame, bound)
                }
            };
            let risk = touch(Frame::SEAT, seat_departing);
            // Further stops: each its own test, in its own frame.
            let mut other_risk = false;
            for k in 1..stops {
                let frame = model.stop_bound(k).frame();
                other_risk |= touch(frame, departing == Some(k));
            }
            let want_max = opts.maxima && v0 > 0.0 && v1 <= 0.0;
            let want_samples = match opts.sampling {
                Sampling::Every(_) => self.next_sample <= step.t1(),
                Sampling::Dense(n) => n > 1,
                Sampling::None | Sampling::Steps => false,
            };
            let mut scan = contact::Scan::default();
            let mut dense = None;
            let mut stop = 0;
            if risk || other_risk || want_max || want_samples {
                let before = st.nfev();
                let d = st.dense(&f, &step);
                if !(risk || other_risk || want_max) {
                    // A dense output only for samples: not the run's work.
                    self.drawing_nfev += st.nfev() - before;
                }
                match d {
                    Some(d) => {
                        if !risk && want_max {
                            scan.maxima = contact::maxima(&d, vel, Frame::SEAT, contact::SAMPLES);
                        } else if risk {
                            scan = contact::scan(
                                &d,
                                pos,
                                vel,
                                Frame::SEAT,
                                seat_departing,
                                opts.maxima,
                                contact::SAMPLES,
                                Some(bound),
                            );
                        }
                        if other_risk {
                            for k in 1..stops {
                                let frame = model.stop_bound(k).frame();
                                let sk = contact::scan(
                                    &d,
                                    pos,
                                    vel,
                                    frame,
                                    departing == Some(k),
                                    false,
                                    contact::SAMPLES,
                                    Some(bound),
                                );
                                if let Some(th) = sk.contact {
                                    if scan.contact.is_none_or(|c| th < c) {
                                        scan.contact = Some(th);
                                        stop = k;
                                    }
                                }
                            }
                            if let Some(th) = scan.contact {
                                scan.maxima.retain(|&m| m <= th);
                            }
                        }
                        dense = Some(d);
                    }
                    None => {
                        // An extra stage left the domain: retry with a shorter step.
                        self.h = h * 0.5;
                        continue;
                    }
                }
            }
            let t_stop = match (scan.contact, &dense) {
                (Some(th), Some(d)) => d.time(th),
                _ => step.t1(),
            };
            if let Some(d) = &dense {
                self.samples_dense(Frame::SEAT, d, t_stop);
                for th in std::mem::take(&mut scan.maxima) {
                    let y = d.eval(th);
                    self.t = d.time(th);
                    self.emit(Event::Maximum { t: d.time(th), y })?;
                }
            }
            if let (Some(th), Some(d)) = (scan.contact, &dense) {
                // The contact state, put on the stop exactly, moving into it (or at rest).
                let frame = model.stop_bound(stop).frame();
                let mut zc = frame.to(&d.eval(th), pos, vel);
                zc[pos] = 0.0;
                zc[vel] = zc[vel].min(0.0);
                let yc = frame.from(&zc, pos, vel);
                let tc = if th == 0.0 { step.t0 } else { d.time(th) };
                if th == 0.0 && departing == Some(stop) && zc[vel] == 0.0 {
                    // The flight never left the stop it was leaving at rest: the force on
                    // it is zero within rounding. The system rests there (a graze at the
                    // same instant would start the same flight again, forever).
                    self.t = tc;
                    self.y = yc;
                    self.emit(Event::Stick {
                        t: tc,
                        y: yc,
                        error: 0.0,
                    })?;
                    break Ok(Phase::Resting(stop));
                }
                self.t = tc;
                self.y = yc;
                self.sample_point(tc, &yc);
                let h_prev = h;
                let next = self.contact(stop, tc, yc);
                if self.h == 0.0 {
                    self.h = h_prev;
                }
                break next;
            }
            self.t = if step.t1() >= self.t_end {
                self.t_end
            } else {
                step.t1()
            };
            self.y = step.y1;
            fy = step.f1;
            self.h = step.h_next;
            departing = None;
            let (t, y) = (self.t, self.y);
            self.sample_point(t, &y);
            if let Some(tol) = opts.settle_tol {
                let size = |v: &[f64; N]| v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
                if size(&fy) <= tol * (1.0 + size(&y)) {
                    self.settled = true;
                    break Ok(Phase::Flight { departing });
                }
            }
        };
        self.stats.nfev += st.nfev();
        self.stats.rejected += st.rejected();
        self.stats.series_steps += st.series_steps();
        result
    }

    /// Handles a contact with stop `k` at `(t, yc)` (on the stop, moving into it or at rest).
    fn contact(&mut self, k: usize, t: f64, yc: [f64; N]) -> Result<Phase, Error> {
        let model: &M = self.sim.model;
        if k == 0 {
            self.contact_on(model, Frame::SEAT, 0, t, yc)
        } else {
            let view = AtStop::new(model, k);
            self.contact_on(&view, view.frame(), k, t, yc)
        }
    }

    /// The chatter memories of stop `k` (each stop keeps its own sequences).
    fn memories(&mut self, k: usize) -> (SeriesMemory, Recurrence<N>) {
        if k == 0 {
            (
                std::mem::take(&mut self.series),
                std::mem::take(&mut self.recurrence),
            )
        } else {
            if self.others.len() < k {
                self.others.resize_with(k, Default::default);
            }
            std::mem::take(&mut self.others[k - 1])
        }
    }

    fn keep_memories(&mut self, k: usize, memory: (SeriesMemory, Recurrence<N>)) {
        if k == 0 {
            (self.series, self.recurrence) = memory;
        } else {
            self.others[k - 1] = memory;
        }
    }

    /// Handles a contact on the seat of `seat`: the model itself (stop 0), or its view from
    /// stop `k` in `frame`. `yc` and every state reported are in the model's coordinates.
    fn contact_on<S: ImpactingSystem<N>>(
        &mut self,
        seat: &S,
        frame: Frame,
        k: usize,
        t: f64,
        yc: [f64; N],
    ) -> Result<Phase, Error> {
        let opts = self.sim.opts;
        let (pos, vel) = (M::POS, M::VEL);
        let back = |z: &[f64; N]| frame.from(z, pos, vel);
        let zc = frame.to(&yc, pos, vel);
        let speed = -zc[vel];
        let force = seat.seat_force(&zc);
        let after = seat.impact(&zc);
        let r_eff = if speed > 0.0 { after[vel] / speed } else { 0.0 };
        self.t = t;
        if force >= 0.0 && speed <= opts.graze_velocity {
            self.emit(Event::Graze { t, y: yc })?;
            let mut z = after;
            z[pos] = 0.0;
            z[vel] = z[vel].max(0.0);
            self.y = back(&z);
            self.h = 0.0;
            return Ok(Phase::Flight { departing: Some(k) });
        }
        if force < 0.0 && speed <= opts.velocity_floor {
            let tail = if r_eff < 1.0 {
                2.0 * speed * r_eff / (-force * (1.0 - r_eff))
            } else {
                f64::INFINITY
            };
            let mut z = zc;
            z[vel] = 0.0;
            let y = back(&z);
            self.y = y;
            self.emit(Event::Stick { t, y, error: tail })?;
            return Ok(Phase::Stuck(k));
        }
        let after_y = back(&after);
        self.emit(Event::Impact {
            t,
            before: yc,
            after: after_y,
        })?;
        self.y = after_y;
        self.sample_point(t, &after_y);
        if after[vel] <= 0.0 {
            // A plastic impact (r = 0): stick or lift off at once.
            let mut z = after;
            z[vel] = 0.0;
            self.y = back(&z);
            if force < 0.0 {
                let y = self.y;
                self.emit(Event::Stick { t, y, error: 0.0 })?;
                return Ok(Phase::Stuck(k));
            }
            self.h = 0.0;
            return Ok(Phase::Flight { departing: Some(k) });
        }
        let mut state = after;
        let mut t_now = t;
        let summing = match opts.chatter {
            ChatterMode::Sum { tol } if force < 0.0 => Some(tol),
            _ => None,
        };
        // The map sees one stop: it is tried only where the flights stay clear of the others.
        if let Some(tol) = summing.filter(|_| self.chatter_stays_clear(seat, k, &after)) {
            let (mut memory, mut recurrence) = self.memories(k);
            let t_end = self.t_end;
            // The impacts solved individually, reported once the sequence is known to end
            // before the end time (a sequence taken from an earlier one, or summed without
            // regard to it, that goes past the end is summed again up to the end).
            let mut pending = std::mem::take(&mut self.pending);
            pending.clear();
            let outcome = {
                let mut keep = |ti: f64, before: &[f64; N], after: &[f64; N]| {
                    pending.push((ti, *before, *after));
                };
                if opts.reuse_chatter {
                    recurrence.sum(seat, t, &after, tol, &mut memory, &mut keep)
                } else {
                    chatter::sum_until(seat, t, &after, tol, t_end, &mut memory, &mut keep)
                }
            };
            let outcome = match outcome {
                Outcome::Complete { t: te, .. } | Outcome::Incomplete { t: te, .. }
                    if te > t_end =>
                {
                    pending.clear();
                    let mut keep = |ti: f64, before: &[f64; N], after: &[f64; N]| {
                        pending.push((ti, *before, *after));
                    };
                    chatter::sum_until(seat, t, &after, tol, t_end, &mut memory, &mut keep)
                }
                o => o,
            };
            self.keep_memories(k, (memory, recurrence));
            // The sequence's flights in time order, each impact solved individually reported
            // where its flight lands (a stretch on the seat that spans impacts, the compact
            // form's, after them).
            let pieces = if opts.sampling == Sampling::None {
                Vec::new()
            } else {
                sequence::pieces(seat, t, &after, &pending, &outcome, opts.chatter_samples)
            };
            let mut pieces = pieces.iter().peekable();
            for &(ti, before, after) in &pending {
                while let Some(p) = pieces.next_if(|p| p.t1() <= ti) {
                    self.sample_piece(seat, frame, p);
                }
                let (before, after) = (back(&before), back(&after));
                self.t = ti;
                self.sample_point(ti, &before);
                if let Err(e) = self.emit(Event::Impact {
                    t: ti,
                    before,
                    after,
                }) {
                    self.pending = pending;
                    return Err(e);
                }
                self.sample_point(ti, &after);
            }
            for p in pieces {
                self.sample_piece(seat, frame, p);
            }
            self.pending = pending;
            match outcome {
                Outcome::NotApplicable => {}
                Outcome::Complete {
                    t_start,
                    t: ta,
                    y,
                    impacts,
                    error,
                } => {
                    let y = back(&y);
                    self.t = ta;
                    self.y = y;
                    self.emit(Event::Chatter {
                        t_first: t,
                        t_start,
                        t_end: ta,
                        y,
                        impacts,
                        complete: true,
                        error,
                    })?;
                    self.emit(Event::Stick { t: ta, y, error })?;
                    return Ok(Phase::Stuck(k));
                }
                Outcome::Incomplete {
                    t_start,
                    t: tk,
                    y: z,
                    impacts,
                    error,
                } => {
                    let y = back(&z);
                    self.t = tk;
                    self.sample_point(tk, &y);
                    self.y = y;
                    if impacts > 0 {
                        self.emit(Event::Chatter {
                            t_first: t,
                            t_start,
                            t_end: tk,
                            y,
                            impacts,
                            complete: false,
                            error,
                        })?;
                    }
                    if z[vel] <= 0.0 {
                        // A plastic impact inside the sequence: stick or lift off.
                        let mut z = z;
                        z[vel] = 0.0;
                        self.y = back(&z);
                        if seat.seat_force(&z) < 0.0 {
                            let y = self.y;
                            self.emit(Event::Stick { t: tk, y, error })?;
                            return Ok(Phase::Stuck(k));
                        }
                        self.h = 0.0;
                        return Ok(Phase::Flight { departing: Some(k) });
                    }
                    state = z;
                    t_now = tk;
                }
            }
        }
        // Restart the flight with a step no longer than the predicted flight.
        let a = seat.rhs(&state)[vel];
        self.stats.nfev += 1;
        self.h = if a < 0.0 {
            let tau = -2.0 * state[vel] / a;
            let h_cap = 1.1 * tau;
            if self.h > 0.0 {
                self.h.min(h_cap)
            } else {
                h_cap
            }
        } else {
            self.h
        };
        self.t = t_now;
        self.y = back(&state);
        Ok(Phase::Flight { departing: Some(k) })
    }

    /// Whether a chatter sequence from the post-impact state `after` (in the frame of stop `k`)
    /// stays clear of the model's other stops, which the chatter map does not see. Its first
    /// flight is the highest: on its cubic `v t + a t²/2 + j t³/6` it rises at most
    /// v²/(2|a|) + |j| τ³/6 over its length τ = 2v/|a|. The map is tried only when that height,
    /// with a quarter more for the series' higher terms, lies below the nearest other stop;
    /// otherwise the flights are integrated, each contact with every stop located.
    fn chatter_stays_clear<S: ImpactingSystem<N>>(
        &mut self,
        seat: &S,
        k: usize,
        after: &[f64; N],
    ) -> bool {
        let model = self.sim.model;
        let stops = model.stops();
        if stops == 1 {
            return true;
        }
        let here = model.stop_bound(k).value();
        let nearest = (0..stops)
            .filter(|&j| j != k)
            .map(|j| (model.stop_bound(j).value() - here).abs())
            .fold(f64::INFINITY, f64::min);
        let f = seat.rhs(after);
        self.stats.nfev += 1;
        let (vel, v, a) = (M::VEL, after[M::VEL], f[M::VEL]);
        if a.is_nan() || a >= 0.0 {
            return false;
        }
        let jac = seat.jacobian(after);
        let jerk: f64 = (0..N).map(|i| jac[vel][i] * f[i]).sum();
        let tau = 2.0 * v / -a;
        let rise = v * v / (2.0 * -a) + jerk.abs() * tau * tau * tau / 6.0;
        1.25 * rise < nearest
    }

    /// Samples over one piece of a summed chatter sequence on the stop of `frame` (see
    /// [`sequence`]): a flight integrated from the state after its impact, or a stretch on the
    /// stop with the other components moving linearly. Uniform samples at their grid times;
    /// step samples at the flight's own step ends (and, for [`Sampling::Dense`], points
    /// inside them) and at the stretch's ends.
    fn sample_piece<S: ImpactingSystem<N>>(&mut self, seat: &S, frame: Frame, piece: &Piece<N>) {
        let opts = self.sim.opts;
        let (pos, vel) = (M::POS, M::VEL);
        let back = |z: &[f64; N]| frame.from(z, pos, vel);
        let uniform = matches!(opts.sampling, Sampling::Every(_));
        match *piece {
            Piece::Seat { t0, z0, t1, z1 } => {
                let at = |t: f64| {
                    let s = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
                    back(&std::array::from_fn(|i| z0[i] + s * (z1[i] - z0[i])))
                };
                if let Sampling::Every(dt) = opts.sampling {
                    while self.next_sample <= t1 {
                        let ts = self.next_sample;
                        self.obs.sample(ts, &at(ts));
                        self.advance_sample(dt);
                    }
                } else {
                    self.sample_point(t0, &at(t0));
                    self.sample_point(t1, &at(t1));
                }
            }
            Piece::Flight { t0, z0, t1 } => {
                if uniform && self.next_sample > t1 {
                    return;
                }
                let f = FreeFlight(seat);
                let mut st: Dop853<[f64; N]> = Dop853::new(opts.stepper);
                let (mut tt, mut z, mut fz) = (t0, z0, seat.rhs(&z0));
                let mut h = st.initial_step(&f, &z, &fz).min(t1 - t0);
                while tt < t1 {
                    let Ok(step) = st.advance(&f, tt, &z, &fz, h, t1) else {
                        break;
                    };
                    // Step samples take the points of a dense sampling inside the flight's
                    // steps: a short flight is one step, and its bounce would not show.
                    let points = match opts.sampling {
                        Sampling::Every(_) => u32::from(self.next_sample <= step.t1()),
                        Sampling::Dense(n) => n.max(FLIGHT_POINTS),
                        Sampling::Steps => FLIGHT_POINTS,
                        Sampling::None => 0,
                    };
                    if points > 0 {
                        if let Some(d) = st.dense(&f, &step) {
                            self.samples_dense_at(frame, &d, step.t1(), points);
                        }
                    }
                    tt = step.t1();
                    (z, fz, h) = (step.y1, step.f1, step.h_next);
                    // Landing on the stop: the flight's end is the impact's point.
                    if tt >= t1 || z[pos] < 0.0 {
                        z[pos] = 0.0;
                    }
                    self.sample_point(tt, &back(&z));
                }
                // (Evaluations that only draw a flight are not the run's: not counted.)
            }
        }
    }

    /// Holds the system on stop `k` until its force reaches zero (release) or the end; with
    /// `hold`, until it is positive ([`Phase::Resting`]).
    fn stuck(&mut self, k: usize, hold: bool) -> Result<Phase, Error> {
        let model: &M = self.sim.model;
        if k == 0 {
            self.stuck_on(model, Frame::SEAT, 0, hold)
        } else {
            let view = AtStop::new(model, k);
            self.stuck_on(&view, view.frame(), k, hold)
        }
    }

    /// Holds the system on the seat of `seat` (the model, or its view from stop `k` in
    /// `frame`); states reported are in the model's coordinates.
    fn stuck_on<S: ImpactingSystem<N>>(
        &mut self,
        seat: &S,
        frame: Frame,
        k: usize,
        hold: bool,
    ) -> Result<Phase, Error> {
        let opts = self.sim.opts;
        let (pos, vel) = (M::POS, M::VEL);
        let back = |z: &[f64; N]| frame.from(z, pos, vel);
        let f = |z: &[f64; N]| {
            if seat.in_domain(z) {
                Some(seat.stuck_rhs(z))
            } else {
                None
            }
        };
        let mut st: Dop853<[f64; N]> = Dop853::new(opts.stepper);
        let release = |this: &mut Self, t: f64, mut z: [f64; N]| -> Result<Phase, Error> {
            z[pos] = 0.0;
            z[vel] = 0.0;
            let y = back(&z);
            this.t = t;
            this.y = y;
            this.emit(Event::Release { t, y })?;
            this.sample_point(t, &y);
            this.h = 0.0;
            Ok(Phase::Flight { departing: Some(k) })
        };
        let mut z = frame.to(&self.y, pos, vel);
        // Held at a zero force, it lets go once the force is positive.
        let lets_go = |rho: f64| if hold { rho > 0.0 } else { rho >= 0.0 };
        if lets_go(seat.seat_force(&z)) {
            let t = self.t;
            return release(self, t, z);
        }
        let mut fy = seat.stuck_rhs(&z);
        st.nfev += 1;
        let mut h = st.initial_step(&f, &z, &fy);
        let result = loop {
            if self.t >= self.t_end {
                break Ok(Phase::Stuck(k));
            }
            let step = match st.advance(&f, self.t, &z, &fy, h, self.t_end) {
                Ok(s) => s,
                Err(e) => break Err(e),
            };
            // Sticking spends the step budget and hears a cancel as a flight does.
            if let Err(e) = self.count_step() {
                break Err(e);
            }
            let rho1 = seat.seat_force(&step.y1);
            let need_dense = lets_go(rho1)
                || matches!(opts.sampling, Sampling::Every(_))
                || matches!(opts.sampling, Sampling::Dense(n) if n > 1);
            let dense = if need_dense {
                let before = st.nfev;
                let d = st.dense(&f, &step);
                if !lets_go(rho1) {
                    // A dense output only for samples: not the run's work.
                    self.drawing_nfev += st.nfev - before;
                }
                d
            } else {
                None
            };
            if lets_go(rho1) {
                let Some(d) = dense else {
                    break Err(Error::StepSizeUnderflow {
                        t: self.t,
                        h: step.h,
                    });
                };
                // Held at zero, the first positive force (a force still zero counts as
                // holding).
                let rho = |th: f64| match seat.seat_force(&d.eval(th)) {
                    r if hold && r <= 0.0 => -f64::MIN_POSITIVE,
                    r => r,
                };
                let th = illinois(0.0, 1.0, rho);
                let tr = d.time(th);
                self.samples_dense(frame, &d, tr);
                let zr = d.eval(th);
                break release(self, tr, zr);
            }
            if let Some(d) = &dense {
                self.samples_dense(frame, d, step.t1());
            }
            self.t = if step.t1() >= self.t_end {
                self.t_end
            } else {
                step.t1()
            };
            z = step.y1;
            z[pos] = 0.0;
            z[vel] = 0.0;
            self.y = back(&z);
            fy = step.f1;
            h = step.h_next;
            let (t, y) = (self.t, self.y);
            self.sample_point(t, &y);
            // Resting on a stop other than the seat (a pseudo-equilibrium) settles like a
            // flight on an equilibrium. The seat keeps its sticking phase to the end.
            if let (Some(tol), true) = (opts.settle_tol, k > 0) {
                let size = |v: &[f64; N]| v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
                if size(&fy) <= tol * (1.0 + size(&z)) {
                    self.settled = true;
                    break Ok(Phase::Stuck(k));
                }
            }
        };
        self.stats.nfev += st.nfev;
        self.stats.rejected += st.rejected;
        result
    }
}

/// Root of a scalar function with `phi(a) < 0 <= phi(b)` by the Illinois variant of regula
/// falsi (derivative-free; exact in one step for a linear `phi`).
fn illinois(mut a: f64, mut b: f64, phi: impl Fn(f64) -> f64) -> f64 {
    let (mut fa, mut fb) = (phi(a), phi(b));
    if fb == 0.0 {
        return b;
    }
    let mut side = 0;
    for _ in 0..200 {
        let x = (a * fb - b * fa) / (fb - fa);
        if !x.is_finite() || (b - a).abs() <= 4.0 * f64::EPSILON * b.abs().max(1e-300) {
            break;
        }
        let fx = phi(x);
        if fx == 0.0 {
            return x;
        }
        if (fx < 0.0) == (fa < 0.0) {
            a = x;
            fa = fx;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            b = x;
            fb = fx;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
        if (b - a).abs() <= 4.0 * f64::EPSILON * b.abs().max(1.0) {
            break;
        }
    }
    b
}
