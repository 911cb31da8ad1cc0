//! The attractor reached from a start: a transient is discarded, a window is recorded
//! (impacts, maxima of the position, sticking), and the motion is classified from those section
//! records.

use crate::equilibria::pseudo_equilibrium;
use crate::model::ImpactingSystem;
use crate::sim::{Event, Observer, SimOptions, Simulator, Stop};
use crate::Error;
use serde::{Deserialize, Serialize};

/// The kind of attractor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Class {
    /// The motion settles on an equilibrium (or decays towards one).
    Equilibrium,
    /// A periodic oscillation that does not touch the seat.
    Periodic,
    /// A periodic motion with `k` impacts per period.
    ImpactingPeriodic(u32),
    /// Complete chatter with sticking on the seat (periodic: every cycle leaves from release).
    ChatterSticking,
    /// Held on a stop other than the seat to the end of the window, at rest there or drifting
    /// towards a stable pseudo-equilibrium on it (e.g. a valve pinned at full lift).
    Pinned,
    /// A periodic motion with `k` impacts per period at stops other than the seat and none on
    /// the seat (e.g. a valve bouncing against its upper stop).
    ImpactingStop(u32),
    /// No period found within the window.
    Irregular,
}

impl Class {
    /// The name used in tables: `equilibrium`, `periodic`, `impacting-periodic-k`,
    /// `chatter-sticking`, `pinned`, `impacting-stop-k`, `irregular`.
    pub fn name(&self) -> String {
        match self {
            Class::Equilibrium => "equilibrium".into(),
            Class::Periodic => "periodic".into(),
            Class::ImpactingPeriodic(k) => format!("impacting-periodic-{k}"),
            Class::ChatterSticking => "chatter-sticking".into(),
            Class::Pinned => "pinned".into(),
            Class::ImpactingStop(k) => format!("impacting-stop-{k}"),
            Class::Irregular => "irregular".into(),
        }
    }

    /// Parses a name written by [`Class::name`].
    pub fn parse(s: &str) -> Option<Class> {
        Some(match s {
            "equilibrium" => Class::Equilibrium,
            "periodic" => Class::Periodic,
            "chatter-sticking" => Class::ChatterSticking,
            "pinned" => Class::Pinned,
            "irregular" => Class::Irregular,
            _ => match s.strip_prefix("impacting-stop-") {
                Some(k) => Class::ImpactingStop(k.parse().ok()?),
                None => {
                    Class::ImpactingPeriodic(s.strip_prefix("impacting-periodic-")?.parse().ok()?)
                }
            },
        })
    }
}

/// What a section sample records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SampleKind {
    /// An impact on the seat: `value` is the velocity just before it.
    Impact,
    /// An impact at another stop (an upper lift stop): `value` is the velocity just before it.
    StopImpact,
    /// A maximum of the position: `value` is the position.
    Maximum,
}

impl SampleKind {
    /// The name used in tables: `impact`, `stop-impact`, `maximum`.
    pub fn name(&self) -> &'static str {
        match self {
            SampleKind::Impact => "impact",
            SampleKind::StopImpact => "stop-impact",
            SampleKind::Maximum => "maximum",
        }
    }
}

/// One section sample of the window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SectionSample {
    /// Kind of section.
    pub kind: SampleKind,
    /// Time.
    pub t: f64,
    /// Velocity at impact, or position at a maximum.
    pub value: f64,
    /// The last state component there (the pressure y3 for the valve).
    pub last: f64,
}

/// Lengths and tolerances of the classification run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WindowSettings {
    /// Time discarded before recording.
    pub transient: f64,
    /// Length of the recorded window.
    pub window: f64,
    /// Relative tolerance for matching section samples one period apart.
    pub period_tol: f64,
    /// Longest period searched, in section samples.
    pub max_period: usize,
}

impl Default for WindowSettings {
    fn default() -> Self {
        WindowSettings::DEFAULT
    }
}

/// Longest time a classification may simulate, transient and window together: a million time
/// units, thousands of times the defaults (the valve's periods are of order 1 to 10). A longer
/// request is refused before any work, instead of running into the step budget (a transient
/// of 1e300 ran 40 s for each point before failing).
pub const MAX_SPAN: f64 = 1e6;

impl WindowSettings {
    /// The window of one classification (an orbit's start, a sweep's point): 300 time units
    /// of transient, 200 classified.
    pub const DEFAULT: WindowSettings = WindowSettings {
        transient: 300.0,
        window: 200.0,
        period_tol: 1e-4,
        max_period: 128,
    };

    /// A window read straight after a run that has already settled: no transient, a window
    /// of `window` time units (what the explorer's readout classifies a run's end with).
    pub fn readout(window: f64) -> Self {
        WindowSettings {
            transient: 0.0,
            window,
            ..WindowSettings::default()
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.transient.is_finite() && self.transient >= 0.0) {
            return Err(Error::setting(
                "transient",
                self.transient,
                "must be finite and >= 0",
            ));
        }
        if !(self.window.is_finite() && self.window > 0.0) {
            return Err(Error::setting(
                "window",
                self.window,
                "must be finite and > 0",
            ));
        }
        if self.transient + self.window > MAX_SPAN {
            return Err(Error::setting(
                "transient + window",
                self.transient + self.window,
                &format!("must be at most {MAX_SPAN:e} time units"),
            ));
        }
        if !(self.period_tol > 0.0 && self.period_tol < 1.0) {
            return Err(Error::setting(
                "period_tol",
                self.period_tol,
                "must lie in (0, 1)",
            ));
        }
        Ok(())
    }
}

/// The classified attractor reached from a start.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Attractor {
    /// The class.
    pub class: Class,
    /// The period, where one was found.
    pub period: Option<f64>,
    /// Peak-to-peak amplitude of the position over the window (for the valve: of the lift).
    pub amplitude: f64,
    /// Largest position in the window.
    pub max_position: f64,
    /// Largest impact speed in the window (0 without impacts).
    pub max_impact_velocity: f64,
    /// Time average of the last state component over the window (for the valve: the mean
    /// pressure), by the trapezoidal rule over the run's step points.
    pub mean_last: f64,
    /// Largest value of the last state component in the window (the peak pressure).
    pub max_last: f64,
    /// Largest value of the last state component over the transient, at its step points
    /// (for the valve: the highest pressure on the way from the start, in a carried sweep
    /// the previous value's state); the start's value without a transient.
    pub max_last_transient: f64,
    /// Impacts resolved in the window (at every stop).
    pub impacts: usize,
    /// Sticking phases in the window.
    pub sticks: usize,
    /// Section samples of the window, in time order.
    pub samples: Vec<SectionSample>,
    /// State at the end of the run (the start of the next value in a carried sweep).
    pub y_end: Vec<f64>,
    /// The whole state just before the window's last impact (any dimension).
    pub last_impact_state: Option<Vec<f64>>,
    /// The whole state at the window's last maximum of the position.
    pub last_maximum_state: Option<Vec<f64>>,
}

/// The largest last component of the samples (the transient's peak).
struct PeakOfLast(f64);

impl<const N: usize> Observer<N> for PeakOfLast {
    fn sample(&mut self, _t: f64, y: &[f64; N]) {
        self.0 = self.0.max(y[N - 1]);
    }
}

/// Records the window.
struct WindowObserver {
    samples: Vec<SectionSample>,
    stick_times: Vec<f64>,
    /// Whether the run ends held on a stop other than the seat (a stick there, no release).
    held_off_seat: bool,
    max_pos: f64,
    min_pos: f64,
    /// Peak-to-peak range of the position in the first and second half of the window.
    halves: [(f64, f64); 2],
    half_time: f64,
    pos: usize,
    vel: usize,
    last_impact: Vec<f64>,
    last_maximum: Vec<f64>,
    /// The previous sample's time and last component, the integral of the last component and
    /// the time it spans, and its largest value.
    prev: Option<(f64, f64)>,
    area: f64,
    span: f64,
    max_last: f64,
}

impl<const N: usize> Observer<N> for WindowObserver {
    fn event(&mut self, e: &Event<N>) {
        match *e {
            Event::Impact { t, before, .. } if before[self.pos] != 0.0 => {
                self.samples.push(SectionSample {
                    kind: SampleKind::StopImpact,
                    t,
                    value: before[self.vel],
                    last: before[N - 1],
                })
            }
            Event::Impact { t, before, .. } => {
                self.last_impact.clear();
                self.last_impact.extend_from_slice(&before);
                self.samples.push(SectionSample {
                    kind: SampleKind::Impact,
                    t,
                    value: before[self.vel],
                    last: before[N - 1],
                })
            }
            Event::Maximum { t, y } => {
                self.last_maximum.clear();
                self.last_maximum.extend_from_slice(&y);
                self.max_pos = self.max_pos.max(y[self.pos]);
                self.samples.push(SectionSample {
                    kind: SampleKind::Maximum,
                    t,
                    value: y[self.pos],
                    last: y[N - 1],
                });
            }
            Event::Stick { t, y, .. } => {
                self.stick_times.push(t);
                self.held_off_seat = y[self.pos] != 0.0;
            }
            Event::Release { .. } => self.held_off_seat = false,
            _ => {}
        }
    }
    fn sample(&mut self, t: f64, y: &[f64; N]) {
        let last = y[N - 1];
        if let Some((t0, v0)) = self.prev {
            if t > t0 {
                self.area += 0.5 * (v0 + last) * (t - t0);
                self.span += t - t0;
            }
        }
        self.prev = Some((t, last));
        self.max_last = self.max_last.max(last);
        let p = y[self.pos];
        self.max_pos = self.max_pos.max(p);
        self.min_pos = self.min_pos.min(p);
        let h = &mut self.halves[usize::from(t >= self.half_time)];
        *h = (h.0.min(p), h.1.max(p));
    }
}

/// Smallest `k` for which the values repeat every `k` samples over the last `3k` (at least),
/// with the time of `k` samples as the period.
fn find_period(values: &[(f64, f64, f64)], tol: f64, max_k: usize) -> Option<(usize, f64)> {
    let n = values.len();
    let scale = values
        .iter()
        .fold(0.0f64, |m, v| m.max(v.1.abs()).max(v.2.abs()))
        + 1e-12;
    (1..=max_k.min(n / 3)).find_map(|k| {
        let m = (n - k).min(3 * k.max(4));
        let ok = (n - k - m..n - k).all(|i| {
            (values[i].1 - values[i + k].1).abs() <= tol * scale
                && (values[i].2 - values[i + k].2).abs() <= tol * scale
        });
        ok.then(|| (k, values[n - 1].0 - values[n - 1 - k].0))
    })
}

/// The lowest bounce of summed chatter the window's statistics see, relative to the first.
pub const STATISTICS_MIN_LIFT: f64 = 1e-3;

/// Runs `model` from `y0` through a transient and a window and classifies the motion.
pub fn attractor<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    y0: [f64; N],
    opts: &SimOptions,
    w: &WindowSettings,
) -> Result<Attractor, Error> {
    w.validate()?;
    let mut o = *opts;
    o.maxima = true;
    o.sampling = crate::sim::Sampling::Steps;
    // The statistics (mean and peak pressure, largest lift) see the bounces of summed chatter
    // down to a thousandth of the first; every bounce, as a figure draws it, cost the sweeps
    // of the geometry section a fifth of their time, and moved the mean pressure by 2.5e-15
    // relative at most (six valves, 100 time units; the compact form, the sequence on the
    // seat, by 6e-5).
    o.chatter_samples = crate::sim::ChatterSamples::Motion {
        min_lift: STATISTICS_MIN_LIFT,
    };
    o.settle_tol = Some(o.settle_tol.unwrap_or(1e-9));
    let sim = Simulator::new(model, o)?;
    let mut y = y0;
    let mut settled = false;
    let mut peak = PeakOfLast(y0[N - 1]);
    if w.transient > 0.0 {
        let quiet = Simulator::new(
            model,
            SimOptions {
                sampling: crate::sim::Sampling::Steps,
                maxima: false,
                ..o
            },
        )?;
        let s = quiet.run(0.0, y0, w.transient, &mut peak)?;
        if let Stop::Failed(e) = s.stop {
            return Err(e);
        }
        settled = s.stop == Stop::Settled;
        y = s.y_end;
    }
    let mut obs = WindowObserver {
        samples: Vec::new(),
        stick_times: Vec::new(),
        // Settled in the transient at rest on a stop other than the seat: held there.
        held_off_seat: settled && y[M::VEL] == 0.0 && model.stop_of(&y).is_some_and(|k| k > 0),
        max_pos: y[M::POS],
        min_pos: y[M::POS],
        halves: [(f64::INFINITY, f64::NEG_INFINITY); 2],
        half_time: 0.5 * w.window,
        pos: M::POS,
        vel: M::VEL,
        last_impact: Vec::new(),
        last_maximum: Vec::new(),
        prev: None,
        area: 0.0,
        span: 0.0,
        max_last: y[N - 1],
    };
    if !settled {
        let s = sim.run(0.0, y, w.window, &mut obs)?;
        if let Stop::Failed(e) = s.stop {
            return Err(e);
        }
        settled = s.stop == Stop::Settled;
        y = s.y_end;
    }
    let impacts: Vec<(f64, f64, f64)> = obs
        .samples
        .iter()
        .filter(|s| s.kind == SampleKind::Impact)
        .map(|s| (s.t, s.value, s.last))
        .collect();
    let maxima: Vec<(f64, f64, f64)> = obs
        .samples
        .iter()
        .filter(|s| s.kind == SampleKind::Maximum)
        .map(|s| (s.t, s.value, s.last))
        .collect();
    let stop_impacts: Vec<(f64, f64, f64)> = obs
        .samples
        .iter()
        .filter(|s| s.kind == SampleKind::StopImpact)
        .map(|s| (s.t, s.value, s.last))
        .collect();
    let max_impact_velocity = impacts
        .iter()
        .chain(&stop_impacts)
        .fold(0.0f64, |m, s| m.max(s.1.abs()));
    let amplitude = (obs.max_pos - obs.min_pos).max(0.0);
    // A motion whose peak-to-peak amplitude is below the period tolerance is at rest.
    let at_rest = amplitude <= w.period_tol * (1.0 + obs.max_pos.abs());
    let (class, period) = if obs.held_off_seat {
        // Held on a stop other than the seat: at rest there, or drifting towards a stable
        // pseudo-equilibrium on it (pinned); or drifting towards a release the window did not
        // reach (no attractor found).
        let heading_to_rest = || {
            model
                .stop_of(&y)
                .and_then(|k| pseudo_equilibrium(model, k, &y).ok())
                .is_some_and(|p| p.stable)
        };
        if settled || heading_to_rest() {
            (Class::Pinned, None)
        } else {
            (Class::Irregular, None)
        }
    } else if settled
        || (at_rest && impacts.is_empty() && stop_impacts.is_empty() && obs.stick_times.is_empty())
    {
        (Class::Equilibrium, None)
    } else if !obs.stick_times.is_empty() {
        let st = &obs.stick_times;
        let period = (st.len() >= 2).then(|| st[st.len() - 1] - st[st.len() - 2]);
        (Class::ChatterSticking, period)
    } else if impacts.len() >= 3 {
        match find_period(&impacts, w.period_tol, w.max_period) {
            Some((k, p)) => (Class::ImpactingPeriodic(k as u32), Some(p)),
            None => (Class::Irregular, None),
        }
    } else if impacts.is_empty() && stop_impacts.len() >= 3 {
        match find_period(&stop_impacts, w.period_tol, w.max_period) {
            Some((k, p)) => (Class::ImpactingStop(k as u32), Some(p)),
            None => (Class::Irregular, None),
        }
    } else if maxima.len() >= 3 {
        // Without impacts: an oscillation whose range shrinks over the window decays towards
        // the equilibrium; one that grows is still a transient.
        let range = |h: (f64, f64)| (h.1 - h.0).max(0.0);
        let (first, second) = (range(obs.halves[0]), range(obs.halves[1]));
        if second < 0.9 * first {
            (Class::Equilibrium, None)
        } else if second > 1.1 * first {
            (Class::Irregular, None)
        } else {
            match find_period(&maxima, w.period_tol, w.max_period.min(16)) {
                Some((_, p)) => (Class::Periodic, Some(p)),
                None => (Class::Irregular, None),
            }
        }
    } else {
        (Class::Equilibrium, None)
    };
    Ok(Attractor {
        class,
        period,
        amplitude,
        max_position: obs.max_pos,
        max_impact_velocity,
        mean_last: if obs.span > 0.0 {
            obs.area / obs.span
        } else {
            y[N - 1]
        },
        max_last: obs.max_last.max(y[N - 1]),
        max_last_transient: peak.0,
        impacts: impacts.len() + stop_impacts.len(),
        sticks: obs.stick_times.len(),
        samples: obs.samples,
        y_end: y.to_vec(),
        last_impact_state: (!obs.last_impact.is_empty()).then_some(obs.last_impact),
        last_maximum_state: (!obs.last_maximum.is_empty()).then_some(obs.last_maximum),
    })
}

#[cfg(test)]
mod tests {
    use super::{WindowSettings, MAX_SPAN};

    /// Transients and windows over a grid that straddles the bound: accepted up to `MAX_SPAN`
    /// together, refused beyond it (also a single ulp beyond), whichever of the two is long.
    #[test]
    fn a_classification_longer_than_its_bound_is_refused() {
        let check = |transient: f64, window: f64| {
            WindowSettings {
                transient,
                window,
                ..WindowSettings::default()
            }
            .validate()
        };
        let mut cases = 0;
        for i in 0..=400 {
            let share = i as f64 / 400.0;
            for scale in [0.5, 0.9, 0.999, 1.0, 1.001, 1.5, 1e3, 1e300] {
                let span = MAX_SPAN * scale;
                let (transient, window) = (span * share, span * (1.0 - share));
                if window <= 0.0 {
                    continue;
                }
                let ok = check(transient, window).is_ok();
                assert_eq!(ok, transient + window <= MAX_SPAN, "{transient} + {window}");
                cases += 1;
            }
        }
        assert!(cases > 3000);
        assert!(check(MAX_SPAN - 1.0, 1.0).is_ok());
        assert!(check(MAX_SPAN - 1.0, 1.0 + 2f64.powi(-32)).is_err());
        assert!(check(0.0, MAX_SPAN).is_ok());
        assert!(check(0.0, f64::from_bits(MAX_SPAN.to_bits() + 1)).is_err());
        let e = check(1e300, 200.0).unwrap_err().to_string();
        assert!(e.contains("transient + window") && e.contains("1e6"), "{e}");
    }
}
