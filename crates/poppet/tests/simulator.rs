#![allow(clippy::needless_range_loop)]
//! The hybrid simulator on the valve: the seat physics against closed forms, tolerance
//! convergence of event times, a contact hidden inside one step, chatter map against
//! resolved chatter, and random runs that must stay physical.

#[macro_use]
mod common;

use poppet::flow::{integrate, Dop853, StepperOptions};
use poppet::model::{ImpactingSystem, VectorField};
use poppet::sim::{ChatterMode, Event, Recorder, Sampling, SimOptions, Simulator, Stop};
use poppet::valve::{Valve, ValveParams};
use proptest::prelude::*;

fn valve(q: f64, delta: f64) -> Valve {
    Valve::new(ValveParams {
        q,
        delta,
        ..ValveParams::default()
    })
    .unwrap()
}

fn tol(rtol: f64) -> SimOptions {
    SimOptions::at_tolerance(rtol)
}

fn run(v: &Valve, opts: SimOptions, y0: [f64; 3], t_end: f64) -> Recorder<3> {
    let mut rec = Recorder::default();
    let stats = Simulator::new(v, opts)
        .unwrap()
        .run(0.0, y0, t_end, &mut rec)
        .unwrap();
    assert_eq!(stats.stop, Stop::Completed);
    rec
}

#[test]
fn every_impact_obeys_the_law_exactly() {
    let v = valve(2.0, 10.0);
    let rec = run(&v, tol(1e-10), [0.1, 0.0, 10.0], 200.0);
    let mut n = 0;
    for e in &rec.events {
        if let Event::Impact { before, after, .. } = e {
            n += 1;
            assert_eq!(before[0], 0.0);
            assert!(before[1] < 0.0);
            assert_eq!(after[0], 0.0);
            assert_eq!(after[1], -v.p.r * before[1]);
            assert_eq!(after[2], before[2]);
        }
    }
    assert!(n > 50, "expected an impacting motion, got {n} impacts");
}

#[test]
fn sticking_lasts_exactly_the_closed_form_and_releases_at_delta() {
    let v = valve(0.1, 20.0);
    let rec = run(&v, tol(1e-10), [0.1, 0.0, 20.0], 60.0);
    let mut pairs = 0;
    let mut stick: Option<(f64, f64)> = None;
    for e in &rec.events {
        match *e {
            Event::Stick { t, y, .. } => stick = Some((t, y[2])),
            Event::Release { t, y } => {
                let (ts, y3) = stick.take().expect("release after a stick");
                let expected = (v.p.delta - y3) / (v.p.beta * v.p.q);
                assert!(
                    ((t - ts) - expected).abs() <= 1e-12 * (1.0 + t),
                    "stuck for {} instead of {expected}",
                    t - ts
                );
                assert!(
                    (y[2] - v.p.delta).abs() <= 1e-12 * v.p.delta,
                    "released at y3 = {}",
                    y[2]
                );
                assert_eq!((y[0], y[1]), (0.0, 0.0));
                pairs += 1;
            }
            _ => {}
        }
    }
    assert!(pairs >= 5, "expected repeated sticking, got {pairs}");
}

#[test]
fn release_does_not_trigger_a_spurious_impact() {
    // Start stuck on the seat below the opening pressure: the valve must lift off cleanly.
    let v = valve(1.0, 10.0);
    let mut o = tol(1e-10);
    o.sampling = Sampling::Steps;
    let rec = run(&v, o, [0.0, 0.0, 9.0], 1.0);
    let kinds: Vec<&str> = rec.events.iter().map(|e| e.kind()).collect();
    assert_eq!(&kinds[..2], &["stick", "release"]);
    let (tr, _) = rec.events[1].time_state();
    assert!((tr - 1.0 / 20.0).abs() < 1e-14);
    // Right after the release the lift follows its Taylor series: with a = βq, y3 − δ = a s,
    // y2 = a s²/2 − κ a s³/6 + ..., so y1 = (a s³/6)(1 − κ s/4 + κ² s²/20 + O(s³)). Sampled on
    // a grid of the dense output (tight absolute tolerance: y1 is of order 1e-9 there), the
    // ratio must match the series to a small fraction of its s² term at every sample; an
    // impact at release or a quadratic lift-off (y1 ~ s²) breaks it by orders of magnitude.
    let mut o = tol(1e-12);
    o.stepper.atol = 1e-20;
    o.sampling = Sampling::Every(1e-4);
    let dense = run(&v, o, [0.0, 0.0, 9.0], 0.06);
    let (a, k) = (v.p.beta * v.p.q, v.p.kappa);
    let mut checked = 0;
    for (t, y) in dense
        .samples
        .iter()
        .filter(|(t, _)| *t > tr + 1e-6 && *t <= tr + 4e-3)
    {
        let s = t - tr;
        let ratio = y[0] / (a * s.powi(3) / 6.0);
        let series = 1.0 - k * s / 4.0 + k * k * s * s / 20.0;
        assert!(
            (ratio - series).abs() < 0.05 * k * k * s * s + 1e-9,
            "s = {s:e}: y1 / (a s³/6) = {ratio}, series {series}"
        );
        checked += 1;
    }
    assert!(checked >= 30, "{checked} samples checked");
    assert!(rec.events[2..]
        .iter()
        .all(|e| e.kind() != "impact" || e.time_state().0 > tr + 0.05));
}

fn impact_times(rec: &Recorder<3>) -> Vec<f64> {
    rec.impacts().iter().map(|(t, _)| *t).collect()
}

#[test]
fn event_times_converge_with_the_tolerance() {
    let v = valve(2.0, 10.0);
    let mut loose = tol(1e-10);
    let mut tight = tol(1e-13);
    loose.sampling = Sampling::None;
    tight.sampling = Sampling::None;
    let a = impact_times(&run(&v, loose, [0.1, 0.0, 10.0], 60.0));
    let b = impact_times(&run(&v, tight, [0.1, 0.0, 10.0], 60.0));
    assert_eq!(a.len(), b.len());
    assert!(a.len() > 20);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "largest event-time difference {worst:e}");
}

#[test]
fn contact_inside_one_step_is_found() {
    // A state whose free orbit dips 1e-6 below the seat (built by integrating the free flow
    // backwards from the minimum), with a large maximum step: step ends stay above the seat,
    // the contact is inside one step.
    let v = valve(2.0, 10.0);
    let back = |y: &[f64; 3]| {
        let f = v.rhs(y);
        Some([-f[0], -f[1], -f[2]])
    };
    let y_min = [-1e-6, 0.0, 11.0];
    let precise = StepperOptions {
        rtol: 1e-13,
        atol: 1e-13,
        ..StepperOptions::default()
    };
    let (y0, _) = integrate(&back, 0.0, y_min, 0.02, precise).unwrap();
    assert!(y0[0] > 0.0 && y0[1] < 0.0);
    let mut opts = tol(1e-8);
    opts.stepper.max_step = 10.0;
    opts.sampling = Sampling::None;
    // A naive sign test at step ends sees nothing.
    let f = |y: &[f64; 3]| Some(v.rhs(y));
    let mut st: Dop853<[f64; 3]> = Dop853::new(opts.stepper);
    let (mut t, mut y, mut fy) = (0.0, y0, v.rhs(&y0));
    let mut h = st.initial_step(&f, &y, &fy);
    let mut naive_contacts = 0;
    while t < 0.5 {
        let s = st.advance(&f, t, &y, &fy, h, 0.5).unwrap();
        if s.y1[0] <= 0.0 {
            naive_contacts += 1;
        }
        (t, y, fy, h) = (s.t1(), s.y1, s.f1, s.h_next);
    }
    assert_eq!(
        naive_contacts, 0,
        "the test case must hide the contact inside a step"
    );
    let rec = run(&v, opts, y0, 0.5);
    let imp = rec.impacts();
    assert!(!imp.is_empty(), "the contact was missed");
    // Independent check: the same run with a small maximum step.
    let mut fine = tol(1e-12);
    fine.stepper.max_step = 1e-4;
    let reference = run(&v, fine, y0, 0.5).impacts();
    assert!(
        (imp[0].0 - reference[0].0).abs() < 1e-9,
        "{} vs {}",
        imp[0].0,
        reference[0].0
    );
    assert!((imp[0].1[1] - reference[0].1[1]).abs() < 1e-8);
}

#[test]
fn a_short_hop_from_the_seat_inside_one_step_is_found() {
    // Leaving the seat slowly while the pressure rises towards lift-off, the valve returns
    // after about 2v/|A| (the first hop) and, if that is missed, rises again before the
    // next sample of a long step: both ends and the first sample lie above the seat.
    // The first impact must be found by both steppers at every tolerance, where the small
    // root of the cubic Taylor polynomial v + A t/2 + J t²/6 puts it (its truncation
    // error is of relative size t·S/J, below 1e-3 here).
    use poppet::flow::Method;
    let (mut checked, delta) = (0, 10.0);
    let m = valve(0.1, delta);
    for gap in [0.005, 0.02, 0.1] {
        for k in 0..20 {
            let speed = 1e-8 * 10f64.powf(3.0 * k as f64 / 19.0);
            let y = [0.0, speed, delta - gap];
            let f = m.rhs(&y);
            let jac = m.jacobian(&y);
            let (a, j) = (f[1], (0..3).map(|i| jac[1][i] * f[i]).sum::<f64>());
            let disc = 0.25 * a * a - 4.0 * (j / 6.0) * speed;
            if disc <= 0.0 {
                continue; // no return before the seat lets go
            }
            let expected = 2.0 * speed / (-0.5 * a + disc.sqrt());
            for method in [Method::Taylor, Method::Dop853] {
                for rtol in [1e-8, 1e-10, 1e-12, 1e-13] {
                    let mut o = tol(rtol);
                    o.chatter = ChatterMode::Resolve;
                    o.flights = method;
                    o.maxima = false;
                    let rec = run(&m, o, y, 0.5);
                    let first = rec.impacts().first().map(|i| i.0);
                    assert!(
                        first.is_some_and(|t| (t - expected).abs() <= 1e-3 * expected),
                        "{method:?} rtol {rtol:e} from {y:?}: first impact {first:?}, expected {expected:e}"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked >= 300, "{checked}");
}

/// First sticking time (with its error estimate) of a cycle started at the release point.
fn first_stick<M: ImpactingSystem<3>>(m: &M, opts: SimOptions) -> (f64, f64) {
    let delta = m.param("delta").unwrap();
    let mut rec = Recorder::default();
    Simulator::new(m, opts)
        .unwrap()
        .run(0.0, [0.0, 0.0, delta], 10.0, &mut rec)
        .unwrap();
    rec.events
        .iter()
        .find_map(|e| match e {
            Event::Stick { t, error, .. } => Some((*t, *error)),
            _ => None,
        })
        .expect("the cycle ends in sticking")
}

fn resolved(rtol: f64) -> SimOptions {
    let mut o = tol(rtol);
    o.chatter = ChatterMode::Resolve;
    o.velocity_floor = 1e-13;
    o
}

fn summed(rtol: f64, chatter_tol: f64) -> SimOptions {
    let mut o = tol(rtol);
    o.chatter = ChatterMode::Sum { tol: chatter_tol };
    o
}

/// The valve, with its series or without, counting every evaluation of its free and held
/// vector fields.
#[derive(Clone)]
struct Counting {
    inner: Valve,
    calls: std::sync::Arc<std::sync::atomic::AtomicU64>,
    series: bool,
}

impl Counting {
    fn count(&self) {
        self.calls
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
}

impl poppet::model::Parameters for Counting {
    fn param_names(&self) -> &'static [&'static str] {
        self.inner.param_names()
    }
    fn param(&self, name: &str) -> Result<f64, poppet::Error> {
        self.inner.param(name)
    }
    fn with_param(&self, name: &str, value: f64) -> Result<Self, poppet::Error> {
        Ok(Counting {
            inner: self.inner.with_param(name, value)?,
            calls: self.calls.clone(),
            series: self.series,
        })
    }
}

impl VectorField<3> for Counting {
    fn name(&self) -> &'static str {
        "counting-valve"
    }
    fn state_names(&self) -> [&'static str; 3] {
        self.inner.state_names()
    }
    fn rhs(&self, y: &[f64; 3]) -> [f64; 3] {
        self.count();
        self.inner.rhs(y)
    }
    fn jacobian(&self, y: &[f64; 3]) -> [[f64; 3]; 3] {
        self.inner.jacobian(y)
    }
    fn in_domain(&self, y: &[f64; 3]) -> bool {
        self.inner.in_domain(y)
    }
}

impl ImpactingSystem<3> for Counting {
    const POS: usize = 0;
    const VEL: usize = 1;
    fn impact(&self, y: &[f64; 3]) -> [f64; 3] {
        self.inner.impact(y)
    }
    fn impact_jacobian(&self, y: &[f64; 3]) -> [[f64; 3]; 3] {
        self.inner.impact_jacobian(y)
    }
    fn stuck_rhs(&self, y: &[f64; 3]) -> [f64; 3] {
        self.count();
        self.inner.stuck_rhs(y)
    }
    fn seat_force(&self, y: &[f64; 3]) -> f64 {
        self.inner.seat_force(y)
    }
    fn taylor<const K: usize>(&self, y: &[f64; 3], c: &mut [[f64; 3]; K]) -> bool {
        self.series && self.inner.taylor(y, c)
    }
}

/// The valve without its Taylor series: the chatter map falls back to the cubic map alone.
fn without_series(v: Valve) -> Counting {
    Counting {
        inner: v,
        calls: Default::default(),
        series: false,
    }
}

#[test]
fn chatter_map_agrees_with_resolved_chatter_within_its_error_estimate() {
    // Reference: every impact resolved at rtol 1e-14 down to velocity 1e-13. Its integration
    // error is bounded by its change from rtol 1e-13 (measured, not assumed).
    let v = valve(0.1, 20.0);
    let (t_ref, e_ref) = first_stick(&v, resolved(1e-14));
    let (t_13, _) = first_stick(&v, resolved(1e-13));
    let integration = (t_ref - t_13).abs();
    assert!(
        integration < 1e-10,
        "reference not converged: {integration:e}"
    );
    let no_series = without_series(v);
    for chatter_tol in [1e-7, 1e-9, 1e-11, 1e-13] {
        for (label, (t, e)) in [
            (
                "series + cubic",
                first_stick(&v, summed(1e-14, chatter_tol)),
            ),
            (
                "cubic only",
                first_stick(&no_series, summed(1e-14, chatter_tol)),
            ),
        ] {
            let bound = e + e_ref + integration;
            assert!(
                (t - t_ref).abs() <= bound,
                "{label}, tol {chatter_tol:e}: {t} vs {t_ref}: {:e} > {bound:e}",
                (t - t_ref).abs()
            );
            assert!(
                e <= chatter_tol,
                "{label}: estimate {e:e} above tolerance {chatter_tol:e}"
            );
            // An error estimate is a sum of sizes: never negative, and not zero for a
            // sequence summed from a truncated series and map.
            assert!(e > 0.0, "{label}, tol {chatter_tol:e}: estimate {e:e}");
        }
    }
}

#[test]
fn summed_chatter_matches_resolved_chatter_over_many_cycles() {
    // Every cycle restarts at the release point, so the sticking intervals of the two modes
    // must agree cycle by cycle (to the integrator's accuracy at rtol 1e-12).
    let v = valve(0.1, 20.0);
    let sum = run(&v, tol(1e-12), [0.0, 0.0, 20.0], 40.0);
    let mut o = resolved(1e-12);
    o.velocity_floor = 1e-12;
    let res = run(&v, o, [0.0, 0.0, 20.0], 40.0);
    let cycles = |r: &Recorder<3>| -> Vec<f64> {
        let mut out = Vec::new();
        let mut last_release = 0.0;
        for e in &r.events {
            match e {
                Event::Stick { t, .. } => out.push(t - last_release),
                Event::Release { t, .. } => last_release = *t,
                _ => {}
            }
        }
        out
    };
    let (a, b) = (cycles(&sum), cycles(&res));
    assert!(a.len() >= 10);
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(
            (x - y).abs() < 1e-9,
            "cycle {i}: release to stick {x} vs {y}"
        );
    }
}

#[test]
fn sticking_time_is_insensitive_to_the_chatter_tolerance() {
    // Where the map takes over does not change the accumulation time beyond the estimates.
    let v = valve(0.1, 20.0);
    let (ta, ea) = first_stick(&v, summed(1e-14, 1e-8));
    let (tb, eb) = first_stick(&v, summed(1e-14, 1e-13));
    assert!((ta - tb).abs() <= ea + eb, "{ta} vs {tb} ({ea:e}, {eb:e})");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let p = ValveParams::default();
    for (name, value) in [
        ("r", 1.0),
        ("r", -0.1),
        ("beta", 0.0),
        ("kappa", -1.0),
        ("q", -1.0),
        ("delta", 0.0),
        ("q", f64::NAN),
        ("delta", f64::INFINITY),
    ] {
        let v = Valve::new(p).unwrap();
        let err = poppet::model::Parameters::with_param(&v, name, value).unwrap_err();
        assert!(err.to_string().contains(name), "{err}");
    }
    let v = Valve::default();
    let sim = Simulator::new(&v, SimOptions::default()).unwrap();
    let mut rec = Recorder::default();
    assert!(sim.run(0.0, [-0.1, 0.0, 10.0], 1.0, &mut rec).is_err());
    assert!(sim.run(0.0, [0.1, 0.0, 0.0], 1.0, &mut rec).is_err());
    assert!(sim.run(0.0, [0.1, 0.0, -1.0], 1.0, &mut rec).is_err());
    assert!(sim.run(0.0, [0.1, f64::NAN, 1.0], 1.0, &mut rec).is_err());
    assert!(sim.run(0.0, [0.1, 0.0, 10.0], 0.0, &mut rec).is_err());
    assert!(sim.run(0.0, [0.1, 0.0, 10.0], -1.0, &mut rec).is_err());
    for bad in [0.0, 1.0, -1e-3, f64::NAN] {
        let mut o = SimOptions::default();
        o.stepper.rtol = bad;
        assert!(Simulator::new(&v, o).is_err());
        let mut o = SimOptions::default();
        o.stepper.atol = bad;
        assert!(Simulator::new(&v, o).is_err());
    }
}

#[test]
fn a_budget_stops_the_run_with_a_clear_error_and_keeps_its_records() {
    let v = valve(0.1, 20.0);
    let mut o = tol(1e-10);
    o.max_events = 50;
    let mut rec = Recorder::default();
    let stats = Simulator::new(&v, o)
        .unwrap()
        .run(0.0, [0.1, 0.0, 20.0], 1000.0, &mut rec)
        .unwrap();
    match &stats.stop {
        Stop::Failed(e) => assert!(e.to_string().contains("event budget"), "{e}"),
        s => panic!("expected a budget stop, got {s:?}"),
    }
    assert_eq!(rec.events.len(), 50);
    assert!(stats.t_end < 1000.0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    #[test]
    fn trajectories_stay_physical(
        q in 0.01f64..10.0, delta in 0.5f64..50.0, kappa in 0.0f64..3.0,
        beta in 1.0f64..50.0, r in 0.0f64..0.95,
        y1 in 0.0f64..2.0, y2 in -5.0f64..5.0, y3 in 0.1f64..60.0,
    ) {
        let v = Valve::new(ValveParams::new(kappa, delta, beta, q, r).unwrap()).unwrap();
        let mut o = tol(1e-8);
        o.sampling = Sampling::Steps;
        o.max_steps = 200_000;
        o.max_events = 200_000;
        let mut rec = Recorder::default();
        let stats = Simulator::new(&v, o).unwrap().run(0.0, [y1, y2, y3], 20.0, &mut rec).unwrap();
        for (t, y) in &rec.samples {
            prop_assert!(y.iter().all(|c| c.is_finite()), "non-finite state at t = {}", t);
            prop_assert!(y[0] >= 0.0, "y1 = {} < 0 at t = {}", y[0], t);
            prop_assert!(y[2] > 0.0, "y3 = {} <= 0 at t = {}", y[2], t);
        }
        prop_assert!(stats.y_end.iter().all(|c| c.is_finite()));
        if let Stop::Failed(e) = &stats.stop {
            // Only a budget may stop a run here.
            prop_assert!(e.to_string().contains("budget"), "{}", e);
        }
    }
}

/// Periodic chatter with sticking (q = 0.1, δ = 20): once the motion has settled, every
/// cycle's sequence starts within 1e-7 of the last one and is taken from it. Every release
/// restarts from the same state, so within a cycle the times since the last release must
/// agree with summing every sequence afresh to within the two runs' largest chatter error
/// estimates. (The starts differ only by rounding here: this checks that reused sequences
/// are replayed and placed in time correctly; the derivatives are checked by the next test.)
#[test]
fn recurring_chatter_taken_from_the_last_sequence_agrees_with_summing_afresh() {
    let v = valve(0.1, 20.0);
    let y0 = [0.1, 0.0, 20.0];
    let go = |reuse: bool| {
        let mut o = tol(1e-10);
        o.reuse_chatter = reuse;
        let mut rec = Recorder::default();
        let stats = Simulator::new(&v, o)
            .unwrap()
            .run(0.0, y0, 400.0, &mut rec)
            .unwrap();
        (rec, stats)
    };
    let (fresh, fresh_stats) = go(false);
    let (reused, reused_stats) = go(true);
    assert_eq!(fresh_stats.chatters_reused, 0);
    assert!(
        reused_stats.chatters_reused + 4 >= reused_stats.sticks && reused_stats.sticks > 100,
        "{} of {} sequences reused",
        reused_stats.chatters_reused,
        reused_stats.sticks
    );
    assert_eq!(fresh.events.len(), reused.events.len());
    let bound = fresh_stats.max_chatter_error + reused_stats.max_chatter_error;
    let (mut release_a, mut release_b) = (0.0, 0.0);
    let (mut worst, mut checked) = (0.0f64, 0);
    for (a, b) in fresh.events.iter().zip(&reused.events) {
        let (ta, tb) = match (a, b) {
            (Event::Chatter { t_end: ta, .. }, Event::Chatter { t_end: tb, .. })
            | (Event::Stick { t: ta, .. }, Event::Stick { t: tb, .. })
            | (Event::Impact { t: ta, .. }, Event::Impact { t: tb, .. })
            | (Event::Release { t: ta, .. }, Event::Release { t: tb, .. })
            | (Event::Maximum { t: ta, .. }, Event::Maximum { t: tb, .. }) => (*ta, *tb),
            (a, b) => panic!("events differ in kind: {a:?} vs {b:?}"),
        };
        // Rounding of the absolute times the relative ones are added to.
        let allowance = bound + 8.0 * f64::EPSILON * ta.abs();
        let d = ((ta - release_a) - (tb - release_b)).abs();
        assert!(
            d <= allowance,
            "event at t = {ta}: {d:e} apart since the release, estimates allow {bound:e}"
        );
        worst = worst.max(d / allowance);
        checked += 1;
        if matches!(a, Event::Release { .. }) {
            (release_a, release_b) = (ta, tb);
        }
    }
    assert!(checked > 5_000, "{checked}");
    eprintln!("worst difference / allowance: {worst:.3}");
}

/// The reuse itself: a sequence taken from a kept one at a start moved inside the probed box
/// agrees with summing it afresh there to within the two estimates, while the move changes
/// the accumulation time by far more than that (so the derivatives do the work).
#[test]
fn a_kept_sequence_moved_by_its_derivatives_matches_a_fresh_sum() {
    use poppet::sim::chatter::{self, Outcome, SeriesMemory};
    use poppet::sim::recurrence::{Recurrence, REACH};
    let v = valve(0.1, 20.0);
    let tol = 1e-11;
    let end = |o: &Outcome<3>| match *o {
        Outcome::Complete {
            t_start,
            t,
            y,
            error,
            ..
        } => (t_start, t, y, error),
        ref other => panic!("not a complete sequence: {other:?}"),
    };
    // The sequence is kept at one time and reused at another (times are kept relative to the
    // start); the fresh sums start at zero.
    let (t_kept, t_reused) = (1.0, 2.5);
    let fresh = |y: &[f64; 3]| {
        let mut impacts = Vec::new();
        let out = chatter::sum(
            &v,
            0.0,
            y,
            tol,
            &mut SeriesMemory::default(),
            &mut |t, _: &[f64; 3], after: &[f64; 3]| impacts.push((t, *after)),
        );
        (end(&out), impacts)
    };
    let start = [0.0, 0.05, 18.0];
    let mut rec = Recurrence::default();
    let mut memory = SeriesMemory::default();
    let mut ignore = |_: f64, _: &[f64; 3], _: &[f64; 3]| {};
    // A first visit is remembered; a second one close by keeps the sequence with derivatives.
    rec.sum(&v, t_kept, &start, tol, &mut memory, &mut ignore);
    let mut again = start;
    again[1] *= 1.0 + 1e-9;
    rec.sum(&v, t_kept, &again, tol, &mut memory, &mut ignore);
    assert_eq!(rec.reused, 0);
    let ((_, t_again, _, _), _) = fresh(&again);
    // The kept sequence's estimate and its probes', summed in the order the recurrence sums
    // them (the series memory, shared along the way, sets each flight's order and so the
    // estimates): the first visit, the second, then each probed component (velocity and
    // pressure) moved by its reach either way.
    let mut mirror = SeriesMemory::default();
    let mut estimate = |y: &[f64; 3]| {
        let out = chatter::sum(
            &v,
            0.0,
            y,
            tol,
            &mut mirror,
            &mut |_, _: &[f64; 3], _: &[f64; 3]| {},
        );
        end(&out).3
    };
    estimate(&start);
    let e_kept = estimate(&again);
    let reach = |i: usize| REACH * (again[i] + REACH);
    let mut slope_error = [0.0; 2];
    for (k, i) in [1, 2].into_iter().enumerate() {
        for sign in [1.0, -1.0] {
            let mut z = again;
            z[i] += sign * reach(i);
            slope_error[k] += estimate(&z) / (2.0 * reach(i));
        }
    }
    for (dv, dp) in [(0.3, 0.0), (0.0, -0.3), (-0.2, 0.2), (0.15, 0.15)] {
        let mut y = again;
        y[1] += dv * REACH * (again[1] + REACH);
        y[2] += dp * REACH * (again[2] + REACH);
        let mut impacts = Vec::new();
        let before = rec.reused;
        let out = rec.sum(
            &v,
            t_reused,
            &y,
            tol,
            &mut memory,
            &mut |t, _: &[f64; 3], after: &[f64; 3]| impacts.push((t - t_reused, *after)),
        );
        assert_eq!(rec.reused, before + 1, "not reused at ({dv}, {dp})");
        let (t_start, t, y_end, e) = end(&out);
        let (t_start, t) = (t_start - t_reused, t - t_reused);
        let ((t_start_ref, t_ref, y_ref, e_ref), impacts_ref) = fresh(&y);
        // The estimate carries the kept sequence's own and the differences' error (the
        // probes' estimates over twice the probe distance, times the distance moved).
        let moved =
            slope_error[0] * (y[1] - again[1]).abs() + slope_error[1] * (y[2] - again[2]).abs();
        assert!(
            e >= (e_kept + moved) * (1.0 - 1e-12),
            "({dv}, {dp}): estimate {e:e} below the kept {e_kept:e} + the differences' {moved:e}"
        );
        assert!(
            (t - t_ref).abs() <= e + e_ref,
            "({dv}, {dp}): {t} vs {t_ref}, estimates {e:e} + {e_ref:e}"
        );
        // Series flights come first here, so the summed part starts after the start.
        assert!(t_start_ref > 0.0, "({dv}, {dp}): no series flights");
        assert!(
            (t_start - t_start_ref).abs() <= e + e_ref,
            "({dv}, {dp}): summed from {t_start} vs {t_start_ref}"
        );
        assert!((y_end[2] - y_ref[2]).abs() <= 1e-9 * y_ref[2]);
        assert!(
            (t_ref - t_again).abs() > 100.0 * (e + e_ref),
            "the move is too small to test the derivatives"
        );
        assert_eq!(impacts.len(), impacts_ref.len());
        for ((ta, ya), (tb, yb)) in impacts.iter().zip(&impacts_ref) {
            assert!((ta - tb).abs() <= e + e_ref, "impact at {tb}: {ta}");
            assert!((ya[1] - yb[1]).abs() <= 1e-9 * yb[1].abs().max(1e-6));
        }
    }
}

/// Where the number of flights solved one by one changes inside the probed box, the probes
/// do not have the kept sequence's shape and cannot be differenced. Around such a boundary
/// (found by bisection in the start speed), sequences taken through the recurrence agree
/// with fresh sums, reused or not: same impacts, times within the two estimates.
#[test]
fn sequences_kept_next_to_a_change_of_their_shape_agree_with_fresh_sums() {
    use poppet::sim::chatter::{self, Outcome, SeriesMemory};
    use poppet::sim::recurrence::{Recurrence, REACH};
    let v = valve(0.1, 20.0);
    let tol = 1e-11;
    let fresh = |speed: f64| {
        let mut impacts = Vec::new();
        let out = chatter::sum(
            &v,
            0.0,
            &[0.0, speed, 18.0],
            tol,
            &mut SeriesMemory::default(),
            &mut |t, _: &[f64; 3], _: &[f64; 3]| impacts.push(t),
        );
        (out, impacts)
    };
    let count = |speed: f64| fresh(speed).1.len();
    // A change of the count between neighbouring speeds, bisected to rounding.
    let speeds: Vec<f64> = (0..60)
        .map(|k| 0.01 * 10f64.powf(k as f64 / 59.0))
        .collect();
    let pair = speeds
        .windows(2)
        .find(|w| count(w[0]) != count(w[1]))
        .expect("a change of the number of series flights");
    let (mut lo, mut hi) = (pair[0], pair[1]);
    while hi - lo > 1e-15 * hi {
        let mid = 0.5 * (lo + hi);
        if count(mid) == count(lo) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let edge = hi;
    let mut compared = 0;
    for k in -6..=6 {
        // Kept a fraction of the box from the edge, then moved inside the box across it.
        let kept = edge * (1.0 + 0.25 * k as f64 * REACH);
        let mut rec = Recurrence::default();
        let mut memory = SeriesMemory::default();
        let mut ignore = |_: f64, _: &[f64; 3], _: &[f64; 3]| {};
        rec.sum(&v, 0.0, &[0.0, kept, 18.0], tol, &mut memory, &mut ignore);
        let again = kept * (1.0 + 1e-9);
        rec.sum(&v, 0.0, &[0.0, again, 18.0], tol, &mut memory, &mut ignore);
        for j in -3..=3 {
            let speed = again * (1.0 + 0.3 * j as f64 * REACH);
            let mut impacts = Vec::new();
            let out = rec.sum(
                &v,
                0.0,
                &[0.0, speed, 18.0],
                tol,
                &mut memory,
                &mut |t, _: &[f64; 3], _: &[f64; 3]| impacts.push(t),
            );
            let (reference, impacts_ref) = fresh(speed);
            assert_eq!(impacts.len(), impacts_ref.len(), "k {k}, j {j}: impacts");
            match (out, reference) {
                (
                    Outcome::Complete { t, error, .. },
                    Outcome::Complete {
                        t: t_ref,
                        error: e_ref,
                        ..
                    },
                ) => {
                    assert!(
                        (t - t_ref).abs() <= error + e_ref,
                        "k {k}, j {j}: {t} vs {t_ref}"
                    );
                    compared += 1;
                }
                (a, b) => panic!("k {k}, j {j}: {a:?} vs {b:?}"),
            }
        }
    }
    // (None of the 91 is reused here. Probes differenced across the edge regardless of
    // their shapes give reuses with the wrong number of impacts.)
    assert_eq!(compared, 91);
}

/// A periodic motion with two chatter sequences per period (starts far apart, each coming
/// back to within rounding): once reuses have paid for the first kept sequence, the second
/// is kept too, and from then on both are taken from the kept ones.
#[test]
fn two_recurring_sequences_are_both_kept_and_reused() {
    use poppet::sim::chatter::SeriesMemory;
    use poppet::sim::recurrence::{Recurrence, PROBES, REACH};
    let v = valve(0.1, 20.0);
    let starts = [[0.0, 0.05, 18.0], [0.0, 0.08, 19.0]];
    let mut rec = Recurrence::default();
    let mut memory = SeriesMemory::default();
    let mut ignore = |_: f64, _: &[f64; 3], _: &[f64; 3]| {};
    let rounds: u64 = 20;
    for k in 0..rounds {
        for y in starts {
            let mut z = y;
            // Rounding-level differences between visits.
            z[2] += (k % 3) as f64 * 1e-3 * REACH * y[2];
            rec.sum(&v, 0.0, &z, 1e-11, &mut memory, &mut ignore);
        }
    }
    assert_eq!(rec.kept, 2, "reused {}", rec.reused);
    // The first is kept at its second visit; the second once the first's reuses reach the
    // cost of its probes (two components, PROBES sums each), plus one visit to remember it.
    let second_kept_after = 2 + 2 * PROBES + 1;
    assert!(
        rec.reused >= 2 * rounds - 2 - second_kept_after,
        "{} of {} sequences reused",
        rec.reused,
        2 * rounds
    );
}

/// A motion whose chatter starts drift (each near the last) must not pay for probes on every
/// sequence: a sequence is kept only once reuses have paid for those kept before.
#[test]
fn a_drifting_start_pays_for_its_probes() {
    use poppet::sim::chatter::SeriesMemory;
    use poppet::sim::recurrence::{Recurrence, PROBES, REACH};
    let v = valve(0.1, 20.0);
    for step in [0.5, 0.9, 1.5] {
        let mut rec = Recurrence::default();
        let mut memory = SeriesMemory::default();
        let mut ignore = |_: f64, _: &[f64; 3], _: &[f64; 3]| {};
        let mut y = [0.0, 0.05, 18.0];
        for _ in 0..60 {
            rec.sum(&v, 0.0, &y, 1e-11, &mut memory, &mut ignore);
            y[2] += step * REACH * (y[2] + REACH);
        }
        // Two probed components (velocity and pressure), PROBES sums each.
        let cost = 2 * PROBES;
        assert!(
            rec.kept <= 1 || cost * (rec.kept - 1) <= rec.reused,
            "step {step}: kept {} for {} reuses",
            rec.kept,
            rec.reused
        );
        eprintln!("step {step}: kept {} reused {}", rec.kept, rec.reused);
    }
}

#[test]
fn the_contact_root_finder_solves_a_linear_guard_with_its_first_secant_step() {
    // The safeguarded root finder starts from the secant through the bracket: on a linear
    // guard that start is the root itself, so it needs the two ends and one more evaluation;
    // on a cubic it still converges to machine precision.
    use poppet::sim::contact::bracketed_root;
    use std::cell::Cell;
    for (a, b, root) in [(0.0, 1.0, 0.3), (-2.0, 5.0, 1.25), (1.0, 3.0, 2.999)] {
        let calls = Cell::new(0);
        let x = bracketed_root(a, b, |x| {
            calls.set(calls.get() + 1);
            (2.0 * (x - root), 2.0)
        });
        assert!(
            (x - root).abs() <= 1e-15 * (1.0 + root.abs()),
            "{x} vs {root}"
        );
        assert_eq!(calls.get(), 3, "[{a}, {b}]: {} evaluations", calls.get());
    }
    let calls = Cell::new(0);
    let x = bracketed_root(0.0, 2.0, |x| {
        calls.set(calls.get() + 1);
        (x * x * x - 2.0, 3.0 * x * x)
    });
    assert!((x - 2f64.cbrt()).abs() < 1e-15);
    assert!(calls.get() <= 10, "{} evaluations", calls.get());
}

#[test]
fn run_statistics_count_what_the_events_record() {
    // The counters of a run are the events it emitted: impacts, summed impacts (the sum over
    // the chatter sequences of their impact counts), chatter sequences, sticks, releases.
    let v = valve(0.1, 20.0);
    let mut rec = Recorder::default();
    let stats = Simulator::new(&v, tol(1e-10))
        .unwrap()
        .run(0.0, [0.0, 0.0, 20.0], 40.0, &mut rec)
        .unwrap();
    let (mut impacts, mut summed, mut chatters, mut sticks, mut releases) = (0, 0, 0, 0, 0);
    for e in &rec.events {
        match e {
            Event::Impact { .. } => impacts += 1,
            Event::Chatter { impacts: n, .. } => {
                chatters += 1;
                summed += n;
            }
            Event::Stick { .. } => sticks += 1,
            Event::Release { .. } => releases += 1,
            _ => {}
        }
    }
    assert!(
        chatters > 3 && summed > chatters,
        "{chatters} sequences, {summed} impacts"
    );
    assert_eq!(stats.impacts, impacts);
    assert_eq!(stats.impacts_summed, summed);
    assert_eq!(stats.chatters, chatters);
    assert_eq!(stats.sticks, sticks);
    assert_eq!(stats.releases, releases);
    // Grazes and maxima: near the smooth cycle's grazing (q = 7.557 at δ = 10), with slow
    // contacts on a seat that does not hold counted as grazes below 0.1.
    let v = valve(7.55, 10.0);
    let mut o = tol(1e-10);
    o.graze_velocity = 0.1;
    let mut rec = Recorder::default();
    let stats = Simulator::new(&v, o)
        .unwrap()
        .run(0.0, [0.1, 0.0, 10.0], 300.0, &mut rec)
        .unwrap();
    let count = |kind: &str| rec.events.iter().filter(|e| e.kind() == kind).count() as u64;
    assert!(count("graze") > 0 && count("maximum") > 100);
    assert_eq!(stats.grazes, count("graze"));
    assert_eq!(stats.maxima, count("maximum"));
    assert_eq!(stats.impacts, count("impact"));
}

#[test]
fn uniform_samples_are_increasing_and_end_at_t_end_once() {
    // Uniform samples lie on the grid t0 + k dt, strictly increasing, and end with one at
    // t_end whether or not the grid lands on it; through summed chatter the pressure stays
    // continuous.
    let v = valve(0.1, 20.0);
    for (dt, t_end) in [(0.25, 1.0), (0.3, 1.0), (1e-3, 3.0), (2e-5, 4.0)] {
        let mut o = tol(1e-10);
        o.sampling = Sampling::Every(dt);
        let rec = run(&v, o, [0.0, 0.0, 20.0], t_end);
        let ts: Vec<f64> = rec.samples.iter().map(|s| s.0).collect();
        assert!(
            ts.windows(2).all(|w| w[1] > w[0]),
            "dt {dt}: times not increasing"
        );
        assert_eq!(*ts.last().unwrap(), t_end, "dt {dt}");
        assert_eq!(ts.iter().filter(|t| **t == t_end).count(), 1);
        // No gap: the k-th sample is at k dt (the last at t_end), through flights, summed
        // chatter and sticking alike.
        let on_grid = (t_end / dt + 1e-9).floor() as usize + 1;
        let expected = on_grid + usize::from((t_end - (on_grid - 1) as f64 * dt) > 1e-9 * dt);
        assert_eq!(ts.len(), expected, "dt {dt}");
        for (k, t) in ts.iter().take(on_grid).enumerate() {
            assert!(
                (t - k as f64 * dt).abs() <= 1e-12 * t_end,
                "dt {dt}: sample {k} at {t}"
            );
        }
        // Inside a summed chatter sequence the samples show the bounces (tested against
        // resolved bounces in tests/chatter_samples.rs): on or above the seat.
        let mut inside = 0;
        for e in &rec.events {
            if let Event::Chatter {
                t_start, t_end: te, ..
            } = e
            {
                for (t, y) in rec.samples.iter().filter(|(t, _)| t > t_start && t < te) {
                    assert!(y[0] >= 0.0, "dt {dt}: at {t}");
                    inside += 1;
                }
            }
        }
        if dt < 1e-4 {
            assert!(inside > 0, "dt {dt}: no sample inside a summed sequence");
        }
        for w in rec.samples.windows(2) {
            let dp = (w[1].1[2] - w[0].1[2]).abs();
            assert!(
                dp < 50.0 * (w[1].0 - w[0].0) + 1e-9,
                "dt {dt}: pressure jumps by {dp} at t = {}",
                w[1].0
            );
            assert!(w[1].1[0] >= 0.0);
        }
    }
}

#[test]
fn a_plastic_impact_under_a_holding_force_sticks_at_once() {
    // r = 0: the impact leaves zero velocity; with the pressure below the opening value the
    // seat force holds, so the valve sticks at the impact time itself.
    let v = Valve::new(ValveParams {
        q: 0.1,
        delta: 20.0,
        r: 0.0,
        ..ValveParams::default()
    })
    .unwrap();
    let rec = run(&v, tol(1e-10), [0.5, -1.0, 12.0], 2.0);
    let impact = rec
        .events
        .iter()
        .position(|e| e.kind() == "impact")
        .expect("an impact");
    let next = &rec.events[impact + 1];
    assert_eq!(next.kind(), "stick", "{:?}", &rec.events[..impact + 2]);
    assert_eq!(next.time_state().0, rec.events[impact].time_state().0);
    // Hitting the seat fast with the pressure just above δ: the seat force pushes it open
    // again, so the plastic impact is followed by lift-off, not by sticking.
    let rec = run(&v, tol(1e-10), [0.01, -5.0, 20.5], 0.05);
    let impact = rec
        .events
        .iter()
        .position(|e| e.kind() == "impact")
        .expect("an impact");
    assert!(
        rec.events[impact + 1..].iter().all(|e| e.kind() != "stick"),
        "{:?}",
        rec.events
    );
}

#[test]
fn an_observer_can_stop_a_run_and_keeps_what_came_before() {
    // An observer that asks to stop once it has seen `n` samples: the run ends at the next ask
    // (every 256 steps) as interrupted, and what it reported agrees with an uninterrupted run
    // up to there.
    struct StopAfter {
        n: usize,
        rec: Recorder<3>,
    }
    impl poppet::sim::Observer<3> for StopAfter {
        fn event(&mut self, e: &Event<3>) {
            self.rec.event(e);
        }
        fn sample(&mut self, t: f64, y: &[f64; 3]) {
            self.rec.sample(t, y);
        }
        fn stop_requested(&self) -> bool {
            self.rec.samples.len() >= self.n
        }
    }
    let v = valve(2.0, 10.0);
    let opts = SimOptions {
        sampling: Sampling::Steps,
        ..tol(1e-10)
    };
    let full = run(&v, opts, [0.1, 0.0, 10.0], 5000.0);
    for n in [1, 300, 1000] {
        let mut o = StopAfter {
            n,
            rec: Recorder::default(),
        };
        let stats = Simulator::new(&v, opts)
            .unwrap()
            .run(0.0, [0.1, 0.0, 10.0], 5000.0, &mut o)
            .unwrap();
        match &stats.stop {
            Stop::Failed(e @ poppet::Error::Interrupted(_)) => {
                let t = stats.t_end;
                assert!(t < 5000.0, "n = {n}: t = {t}");
                assert_eq!(e.to_string(), format!("interrupted at t = {t}"));
            }
            s => panic!("n = {n}: {s:?}"),
        }
        // Stopped at the first ask after the n-th sample: at least one sample per step, asks
        // every 256 steps.
        let got = o.rec.samples.len();
        assert!(got >= n, "n = {n}: {got} samples");
        assert!(
            stats.steps.is_multiple_of(256) && stats.steps <= n as u64 + 256,
            "n = {n}: stopped after {} steps",
            stats.steps
        );
        assert_eq!(o.rec.samples[..], full.samples[..got]);
    }
}

/// A start on a stop is a start (on the seat, as on the upper stop); one beyond either is
/// refused.
#[test]
fn a_start_on_a_stop_is_accepted_and_one_beyond_it_refused() {
    let v = Valve::new(ValveParams {
        q: 2.0,
        delta: 10.0,
        lift_max: Some(1.0),
        ..ValveParams::default()
    })
    .unwrap();
    let sim = Simulator::new(&v, SimOptions::default()).unwrap();
    for y1 in [0.0, 0.5, 1.0] {
        assert!(
            sim.check_start(0.0, [y1, 0.0, 10.0], 1.0).is_ok(),
            "y1 = {y1}"
        );
    }
    for y1 in [-1e-12, 1.0 + 1e-12] {
        assert!(
            sim.check_start(0.0, [y1, 0.0, 10.0], 1.0).is_err(),
            "y1 = {y1}"
        );
    }
}

/// A start at rest on the seat is no contact: where the seat force holds the valve it sticks
/// at once (one stick event at the start, no impact), and where the force is zero or lifts it
/// the run leaves the seat with no event at the start. Pressures on both sides of δ.
#[test]
fn a_start_at_rest_on_the_seat_sticks_or_leaves_without_a_contact() {
    for (q, delta) in [(0.5, 10.0), (5.0, 20.0)] {
        let v = valve(q, delta);
        for k in -40..=40 {
            let gap = 0.01 * k as f64;
            let mut rec = Recorder::default();
            Simulator::new(&v, tol(1e-10))
                .unwrap()
                .run(0.0, [0.0, 0.0, delta + gap], 0.5, &mut rec)
                .unwrap();
            let at_start: Vec<&str> = rec
                .events
                .iter()
                .filter(|e| e.time_state().0 == 0.0)
                .map(|e| e.kind())
                .collect();
            let want: &[&str] = if gap < 0.0 { &["stick"] } else { &[] };
            assert_eq!(at_start, want, "q {q}, δ {delta}, p - δ = {gap}");
        }
    }
}

/// A run that never meets the seat is one free flight: its step counts (accepted and
/// rejected) are those of the stepper integrating the same field alone.
#[test]
fn a_free_flight_counts_the_steps_of_the_stepper_alone() {
    let v = valve(9.5, 10.0);
    let y0 = [2.5, 0.3, 10.5];
    let mut o = tol(1e-10);
    o.flights = poppet::flow::Method::Dop853;
    o.settle_tol = None;
    o.sampling = Sampling::None;
    let stats = Simulator::new(&v, o)
        .unwrap()
        .run(0.0, y0, 40.0, &mut Recorder::default())
        .unwrap();
    assert_eq!(stats.impacts, 0);
    let f = |y: &[f64; 3]| Some(v.rhs(y));
    let (y1, st) = integrate(&f, 0.0, y0, 40.0, o.stepper).unwrap();
    assert!(st.rejected > 0, "the case should reject some steps");
    assert_eq!((stats.steps, stats.rejected), (st.accepted, st.rejected));
    for i in 0..3 {
        assert!((stats.y_end[i] - y1[i]).abs() < 1e-12 * (1.0 + y1[i].abs()));
    }
}

/// With Taylor flights on a model with series, every step of a free flight is a series step;
/// with DOP853 none is.
#[test]
fn a_free_flight_counts_its_series_steps() {
    let v = valve(9.5, 10.0);
    for y0 in [[2.5, 0.3, 10.5], [1.0, -0.2, 9.0], [4.0, 0.0, 11.0]] {
        for (method, series) in [
            (poppet::flow::Method::Taylor, true),
            (poppet::flow::Method::Dop853, false),
        ] {
            let mut o = tol(1e-10);
            o.flights = method;
            o.settle_tol = None;
            let stats = Simulator::new(&v, o)
                .unwrap()
                .run(0.0, y0, 40.0, &mut Recorder::default())
                .unwrap();
            assert_eq!(stats.impacts, 0, "{y0:?}: a free flight");
            assert!(stats.steps > 10, "{y0:?}");
            let want = if series { stats.steps } else { 0 };
            assert_eq!(stats.series_steps, want, "{y0:?}, {method:?}");
        }
    }
}

#[test]
fn simulator_options_refuse_every_setting_outside_their_ranges() {
    // Each range is probed on both sides of its edge; a simulator keeps the options it was
    // given.
    let v = valve(0.1, 20.0);
    let ok = tol(1e-10);
    // Options unlike the defaults in every field the check below reads.
    let mut given = tol(1e-7);
    given.maxima = !given.maxima;
    given.max_events = 12_345;
    assert_ne!(given, SimOptions::default());
    let sim = Simulator::new(&v, given).unwrap();
    assert_eq!(*sim.options(), given);
    let with = |f: &dyn Fn(&mut SimOptions)| {
        let mut o = ok;
        f(&mut o);
        Simulator::new(&v, o).map(|_| ())
    };
    for t in [1e-300, 1e-11, 0.5, 1.0 - 1e-16] {
        assert!(
            with(&|o| o.chatter = ChatterMode::Sum { tol: t }).is_ok(),
            "{t}"
        );
    }
    for t in [0.0, -1e-11, 1.0, 2.0, f64::NAN] {
        assert!(
            with(&|o| o.chatter = ChatterMode::Sum { tol: t }).is_err(),
            "{t}"
        );
    }
    for x in [0.0, 1e-300, 1.0] {
        assert!(with(&|o| o.velocity_floor = x).is_ok());
        assert!(with(&|o| o.graze_velocity = x).is_ok());
    }
    for x in [-1e-300, f64::INFINITY, f64::NAN] {
        assert!(with(&|o| o.velocity_floor = x).is_err(), "{x}");
        assert!(with(&|o| o.graze_velocity = x).is_err(), "{x}");
    }
    assert!(with(&|o| o.sampling = Sampling::Every(1e-300)).is_ok());
    for dt in [0.0, -1.0, f64::INFINITY, f64::NAN] {
        assert!(with(&|o| o.sampling = Sampling::Every(dt)).is_err(), "{dt}");
    }
    assert!(with(&|o| o.settle_tol = Some(1e-300)).is_ok());
    for s in [0.0, -1.0, f64::INFINITY, f64::NAN] {
        assert!(with(&|o| o.settle_tol = Some(s)).is_err(), "{s}");
    }
    assert!(with(&|o| o.max_steps = 1).is_ok() && with(&|o| o.max_events = 1).is_ok());
    assert!(with(&|o| o.max_steps = 0).is_err() && with(&|o| o.max_events = 0).is_err());
    assert!(with(&|o| o.stepper.rtol = 0.0).is_err());
}

#[test]
fn the_evaluation_counter_counts_every_evaluation_of_the_fields() {
    // Chatter resolved impact by impact, so that every evaluation is the integrators' or an
    // impact's: a motion with chatter and sticking (q = 0.1, δ = 20) and an impacting cycle
    // (q = 7, δ = 10), at two tolerances.
    // Both steppers: DOP853 (the model without its series) and Taylor steps (with it; a
    // step's series is not a field evaluation, its end's field is).
    let mut checked = 0;
    for (q, delta, y0) in [(0.1, 20.0, [0.0, 0.0, 20.0]), (7.0, 10.0, [0.3, 0.0, 10.0])] {
        for (rtol, series) in [(1e-8, false), (1e-11, false), (1e-8, true), (1e-11, true)] {
            let m = Counting {
                inner: valve(q, delta),
                calls: Default::default(),
                series,
            };
            let mut o = tol(rtol);
            o.flights = poppet::flow::Method::Taylor;
            o.chatter = ChatterMode::Resolve;
            o.velocity_floor = 1e-9;
            let mut rec = Recorder::default();
            let stats = Simulator::new(&m, o)
                .unwrap()
                .run(0.0, y0, 30.0, &mut rec)
                .unwrap();
            let calls = m.calls.load(std::sync::atomic::Ordering::Relaxed);
            assert_eq!(
                stats.nfev, calls,
                "q {q}, δ {delta}, rtol {rtol:e}, series {series}"
            );
            assert_eq!(stats.series_steps > 0, series);
            assert!(stats.impacts > 0);
            if q < 1.0 {
                assert!(stats.sticks > 0, "no sticking phase to count");
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 8);
}

/// A run records no samples without sampling, and with samples at its steps or on a grid it
/// records its start first, exactly, from starts on and off the seat.
#[test]
fn samples_start_with_the_start_and_none_are_taken_without_sampling() {
    let v = valve(0.1, 20.0);
    for y0 in [[0.0, 0.0, 20.0], [0.3, -0.1, 21.0]] {
        for sampling in [Sampling::None, Sampling::Steps, Sampling::Every(0.01)] {
            let mut o = tol(1e-10);
            o.sampling = sampling;
            let mut rec = Recorder::default();
            Simulator::new(&v, o)
                .unwrap()
                .run(2.5, y0, 3.5, &mut rec)
                .unwrap();
            if sampling == Sampling::None {
                assert!(
                    rec.samples.is_empty(),
                    "{y0:?}: {} samples",
                    rec.samples.len()
                );
            } else {
                assert_eq!(
                    rec.samples.first(),
                    Some(&(2.5, y0)),
                    "{sampling:?}, {y0:?}"
                );
                assert!(rec.samples.len() >= 2, "{sampling:?}, {y0:?}");
            }
        }
    }
}

#[test]
fn uniform_samples_lie_on_the_grid_from_the_runs_own_start() {
    // A run that starts at t0 > 0 samples at t0 + k dt (not at multiples of dt).
    let v = valve(0.1, 20.0);
    for t0 in [2.5, 117.3] {
        for dt in [0.3, 1e-3] {
            let mut o = tol(1e-10);
            o.sampling = Sampling::Every(dt);
            let mut rec = Recorder::default();
            Simulator::new(&v, o)
                .unwrap()
                .run(t0, [0.0, 0.0, 20.0], t0 + 1.0, &mut rec)
                .unwrap();
            let on_grid = (1.0 / dt + 1e-9).floor() as usize + 1;
            assert!(rec.samples.len() >= on_grid, "t0 {t0}, dt {dt}");
            for (k, (t, _)) in rec.samples.iter().take(on_grid).enumerate() {
                let want = t0 + k as f64 * dt;
                assert!(
                    (t - want).abs() <= 1e-12 * (t0 + 1.0),
                    "t0 {t0}, dt {dt}: sample {k} at {t}, grid {want}"
                );
            }
        }
    }
}

#[test]
fn a_run_that_settles_on_the_stable_equilibrium_stops_there() {
    // Above the Hopf point the open equilibrium (y1*, 0, y1* + δ), y1* sqrt(y1* + δ) = q,
    // attracts: with settle_tol the run stops at the first step end where |f(y)| <= tol (1 +
    // |y|) (max norms), which holds at its end state; without it the run goes on to t_end.
    let stable = |q: f64, delta: f64| {
        let v = valve(q, delta);
        let lift = v.equilibrium_lift();
        poppet::equilibria::analyse(&v, &[lift, 0.0, lift + delta]).stable
    };
    let mut cases = Vec::new();
    for delta in [5.0, 10.0, 20.0] {
        // The Hopf point from below on a grid of q, then two values above it.
        let hopf = (1..400)
            .map(|i| 0.1 * i as f64)
            .find(|&q| stable(q, delta))
            .expect("a stable equilibrium below q = 40");
        assert!(!stable(hopf - 0.1, delta));
        cases.extend([(1.3 * hopf, delta), (2.0 * hopf, delta)]);
    }
    for (q, delta) in cases {
        let v = valve(q, delta);
        let lift = v.equilibrium_lift();
        let start = [1.1 * lift, 0.0, lift + delta];
        for settle in [1e-6, 1e-9] {
            let mut o = tol(1e-11);
            o.settle_tol = Some(settle);
            let mut rec = Recorder::default();
            let stats = Simulator::new(&v, o)
                .unwrap()
                .run(0.0, start, 1e4, &mut rec)
                .unwrap();
            assert_eq!(
                stats.stop,
                Stop::Settled,
                "q {q}, δ {delta}, tol {settle:e}"
            );
            assert!(stats.t_end < 1e4);
            let y = stats.y_end;
            let size = |v: &[f64; 3]| v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
            assert!(size(&v.rhs(&y)) <= settle * (1.0 + size(&y)));
            // Settled near the closed-form equilibrium: linearised, J δ = f(y) gives the lift's
            // distance |δ1| = |f3/β + c (f2 + κ f1)| / (√y3 + c) with c = y1 / (2 √y3) (the
            // second-order term adds a relative 1e-3 at most here).
            let f = v.rhs(&y);
            let (beta, kappa) = (ValveParams::default().beta, ValveParams::default().kappa);
            let c = y[0] / (2.0 * y[2].sqrt());
            let linear = (f[2] / beta + c * (f[1] + kappa * f[0])).abs() / (y[2].sqrt() + c);
            assert!(
                ((y[0] - lift).abs() - linear).abs() <= 1e-3 * linear + 1e-13,
                "q {q}, δ {delta}: lift {} from {lift}, linearised {linear:e}",
                y[0]
            );
            o.settle_tol = None;
            let stats = Simulator::new(&v, o)
                .unwrap()
                .run(0.0, start, 50.0, &mut Recorder::default())
                .unwrap();
            assert_eq!((stats.stop, stats.t_end), (Stop::Completed, 50.0));
        }
    }
}

/// A mass held on its seat by gravity against a force `a p`, where `p` relaxes to `target`
/// at rate `rate`. With `a = 0` and `target = 0` it is held for good while `p` decays: the
/// held phase's steps grow to the explicit stepper's stability limit, where some are
/// rejected. With `a > 1`, `target = 1` and `p = 0` at the start the held force `a p − 1`
/// rises, concave, to zero at the closed-form time `ln(a / (a − 1)) / rate`.
#[derive(Debug, Clone, Copy)]
struct Held {
    a: f64,
    rate: f64,
    target: f64,
}

no_parameters!(Held);

impl VectorField<3> for Held {
    fn name(&self) -> &'static str {
        "held"
    }
    fn state_names(&self) -> [&'static str; 3] {
        ["x", "v", "p"]
    }
    fn rhs(&self, y: &[f64; 3]) -> [f64; 3] {
        [y[1], self.a * y[2] - 1.0, self.rate * (self.target - y[2])]
    }
    fn jacobian(&self, _y: &[f64; 3]) -> [[f64; 3]; 3] {
        [[0.0, 1.0, 0.0], [0.0, 0.0, self.a], [0.0, 0.0, -self.rate]]
    }
}

impl ImpactingSystem<3> for Held {
    const POS: usize = 0;
    const VEL: usize = 1;
    fn impact(&self, y: &[f64; 3]) -> [f64; 3] {
        common::seat_impact(0.5, y)
    }
    fn impact_jacobian(&self, _y: &[f64; 3]) -> [[f64; 3]; 3] {
        common::seat_impact_jacobian(0.5)
    }
    fn stuck_rhs(&self, y: &[f64; 3]) -> [f64; 3] {
        [0.0, 0.0, self.rate * (self.target - y[2])]
    }
}

#[test]
fn a_release_under_a_curved_held_force_is_at_its_closed_form_time() {
    // Released late (a near 1: the force flattens before it reaches zero) or early, and
    // with steps long against the relaxation (rate 1 to 1000 over the same tolerance), the
    // release must be where the held force is zero, at the closed-form time.
    let mut checked = 0;
    for rate in [1.0, 50.0, 1000.0] {
        for i in 0..100 {
            let a = 1.0 + 10f64.powf(-3.0 + 4.0 * i as f64 / 99.0);
            let m = Held {
                a,
                rate,
                target: 1.0,
            };
            let exact = (a / (a - 1.0)).ln() / rate;
            for rtol in [1e-8, 1e-12] {
                let mut rec = Recorder::default();
                Simulator::new(&m, tol(rtol))
                    .unwrap()
                    .run(0.0, [0.0, 0.0, 0.0], 2.0 * exact, &mut rec)
                    .unwrap();
                let Some((t, y)) = rec.events.iter().find_map(|e| match e {
                    Event::Release { t, y } => Some((*t, *y)),
                    _ => None,
                }) else {
                    panic!("a {a}, rate {rate}: no release");
                };
                // p at the release from the dense output: within the tolerance of 1/a.
                assert!(
                    (y[2] - 1.0 / a).abs() <= 10.0 * rtol,
                    "a {a}, rate {rate}, rtol {rtol:e}: p {} at the release, 1/a {}",
                    y[2],
                    1.0 / a
                );
                // dt = dp / p'(t) at the release, p' = rate (1 − 1/a).
                let slack = 10.0 * rtol / (rate * (1.0 - 1.0 / a));
                assert!(
                    (t - exact).abs() <= slack + 1e-15 * exact,
                    "a {a}, rate {rate}, rtol {rtol:e}: release at {t}, closed form {exact}"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 600);
}

/// The held phase counts its steps, accepted and rejected, as the stepper takes them: the
/// same as integrating the held field alone over the same time.
#[test]
fn a_held_phase_counts_the_steps_of_the_stepper_alone() {
    let m = Held {
        a: 0.0,
        rate: 50.0,
        target: 0.0,
    };
    let held = |y: &[f64; 3]| Some(m.stuck_rhs(y));
    for t_end in [2.0, 5.0, 20.0] {
        let mut o = tol(1e-10);
        o.settle_tol = None;
        o.sampling = Sampling::None;
        let mut rec = Recorder::default();
        let stats = Simulator::new(&m, o)
            .unwrap()
            .run(0.0, [0.0, 0.0, 1.0], t_end, &mut rec)
            .unwrap();
        assert!(rec
            .events
            .iter()
            .all(|e| !matches!(e, Event::Release { .. })));
        assert!((stats.y_end[2] - (-50.0 * t_end).exp()).abs() < 1e-9);
        let (_, st) = integrate(&held, 0.0, [0.0, 0.0, 1.0], t_end, o.stepper).unwrap();
        assert!(
            st.rejected > 0,
            "t_end {t_end}: the stability limit rejects some steps"
        );
        assert_eq!(
            (stats.steps, stats.rejected),
            (st.accepted, st.rejected),
            "t_end {t_end}"
        );
    }
}

/// An options file from before chatter reuse and the choice of flight stepper reads with
/// reuse on and the automatic stepper, whatever the rest of the file says; the rest reads
/// back as written.
#[test]
fn options_written_before_reuse_and_flight_steppers_read_with_their_defaults() {
    let mut o = tol(1e-7);
    o.reuse_chatter = false;
    o.flights = poppet::flow::Method::Dop853;
    o.max_events = 4321;
    let text = toml::to_string(&o).unwrap();
    let old: String = text
        .lines()
        .filter(|l| !l.starts_with("reuse_chatter") && !l.starts_with("flights"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(old, text);
    let read: SimOptions = toml::from_str(&old).unwrap();
    assert!(read.reuse_chatter);
    assert_eq!(read.flights, poppet::flow::Method::Auto);
    let back = SimOptions {
        reuse_chatter: false,
        flights: poppet::flow::Method::Dop853,
        ..read
    };
    assert_eq!(back, o);
}

/// The end sample: a run whose end lies more than 1e-9 dt past the last grid sample gets one
/// more sample at t_end, and one whose end lies within that of a grid sample does not.
#[test]
fn the_end_gets_its_own_sample_only_when_it_lies_off_the_grid() {
    let v = valve(0.1, 20.0);
    for dt in [0.25, 1e-2] {
        // Past the last grid sample at 1.0 by these fractions of dt.
        for (past, extra) in [(0.0, false), (1e-11, false), (1e-8, true), (0.3, true)] {
            let t_end = 1.0 + past * dt;
            let mut o = tol(1e-10);
            o.sampling = Sampling::Every(dt);
            let mut rec = Recorder::default();
            Simulator::new(&v, o)
                .unwrap()
                .run(0.0, [0.0, 0.0, 20.0], t_end, &mut rec)
                .unwrap();
            let on_grid = (1.0 / dt).round() as usize + 1;
            let last = rec.samples.last().unwrap().0;
            assert_eq!(
                rec.samples.len(),
                on_grid + usize::from(extra),
                "dt {dt}, t_end 1 + {past} dt"
            );
            let want = if extra { t_end } else { 1.0 };
            assert!(
                (last - want).abs() <= 1e-13,
                "dt {dt}, t_end 1 + {past} dt: {last}"
            );
        }
    }
}

/// A run sampled every `dt` may take at most as many samples as its step budget: over a grid
/// of spans, spacings and budgets straddling the bound, `check_start` (and so `run`, before
/// any work) refuses exactly the runs with more, for the valve and for the bouncing ball.
#[test]
fn a_run_with_more_samples_than_its_step_budget_is_refused_before_any_work() {
    let v = valve(2.0, 10.0);
    let ball = poppet::ball::BouncingBall::new(9.81, 0.8).unwrap();
    let mut refused = 0;
    let mut cases = 0;
    for budget in [1u64, 7, 1000, 10_000_000] {
        for i in 0..200 {
            // Sample counts from 0.5 to 2 times the budget, both sides of it.
            let ratio = 0.5 * 4f64.powf(i as f64 / 199.0);
            for t_end in [1.0, 37.5, 2000.0] {
                let dt = t_end / (ratio * budget as f64);
                let opts = SimOptions {
                    sampling: Sampling::Every(dt),
                    max_steps: budget,
                    ..SimOptions::default()
                };
                let want_ok = t_end / dt <= budget as f64;
                let sim = Simulator::new(&v, opts).unwrap();
                let got = sim.check_start(0.0, [0.1, 0.0, 10.0], t_end);
                assert_eq!(
                    got.is_ok(),
                    want_ok,
                    "valve: t_end {t_end}, dt {dt:e}, {budget}"
                );
                let sim = Simulator::new(&ball, opts).unwrap();
                let got = sim.check_start(0.0, [1.0, 0.0], t_end);
                assert_eq!(
                    got.is_ok(),
                    want_ok,
                    "ball: t_end {t_end}, dt {dt:e}, {budget}"
                );
                if let Err(e) = got {
                    assert!(e.to_string().contains("step budget"), "{e}");
                    refused += 1;
                }
                cases += 1;
            }
        }
    }
    assert!(
        refused > cases / 3 && refused < 2 * cases / 3,
        "{refused} of {cases}"
    );
    // The run itself stops there, before observing anything.
    let opts = SimOptions {
        sampling: Sampling::Every(1e-9),
        ..SimOptions::default()
    };
    let mut rec = Recorder::default();
    let sim = Simulator::new(&v, opts).unwrap();
    assert!(sim.run(0.0, [0.1, 0.0, 10.0], 50.0, &mut rec).is_err());
    assert!(rec.samples.is_empty() && rec.events.is_empty());
}

/// The error a run ended with, whether refused at the start or failed part-way.
fn failure<const N: usize>(
    r: Result<poppet::sim::RunStats<N>, poppet::Error>,
) -> Option<poppet::Error> {
    match r {
        Err(e) => Some(e),
        Ok(s) => match s.stop {
            Stop::Failed(e) => Some(e),
            _ => None,
        },
    }
}

/// Counts samples after the first stick and asks to stop once stuck.
#[derive(Default)]
struct StopWhenStuck {
    stuck: bool,
    samples_after: usize,
}

impl<const N: usize> poppet::sim::Observer<N> for StopWhenStuck {
    fn event(&mut self, e: &Event<N>) {
        self.stuck |= matches!(e, Event::Stick { .. });
    }
    fn sample(&mut self, _t: f64, _y: &[f64; N]) {
        self.samples_after += usize::from(self.stuck);
    }
    fn stop_requested(&self) -> bool {
        self.stuck
    }
}

/// A sticking phase spends the step budget and hears a cancel as a flight does. With the flow
/// shut (q = 0) the valve sticks for good after its chatter; the ball rests on the floor for
/// good. With steps of at most 0.01 to t = 10⁴ (a million steps of sticking), a run with a
/// budget of B steps ends with the budget error, and an observer that asks to stop once stuck
/// ends the run within 256 steps of sticking.
#[test]
fn a_sticking_phase_spends_the_step_budget_and_hears_a_cancel() {
    fn check<M: ImpactingSystem<N>, const N: usize>(model: &M, y0: [f64; N], name: &str) {
        let mut opts = SimOptions {
            sampling: Sampling::Steps,
            ..SimOptions::default()
        };
        opts.stepper.max_step = 0.01;
        for budget in [500u64, 2_000, 20_000] {
            let o = SimOptions {
                max_steps: budget,
                ..opts
            };
            let sim = Simulator::new(model, o).unwrap();
            let r = failure(sim.run(0.0, y0, 1e4, &mut Recorder::default()));
            assert!(
                matches!(r, Some(poppet::Error::StepBudget { budget: b, t }) if b == budget && t < 1e4),
                "{name}, budget {budget}: {r:?}"
            );
        }
        let mut w = StopWhenStuck::default();
        let r = failure(
            Simulator::new(model, opts)
                .unwrap()
                .run(0.0, y0, 1e4, &mut w),
        );
        assert!(
            matches!(r, Some(poppet::Error::Interrupted(_))),
            "{name}: {r:?}"
        );
        assert!(
            w.stuck && w.samples_after <= 257,
            "{name}: {}",
            w.samples_after
        );
    }
    check(&valve(0.0, 10.0), [0.0, -0.5, 5.0], "valve");
    check(
        &poppet::ball::BouncingBall::new(9.81, 0.8).unwrap(),
        [1.0, 0.0],
        "ball",
    );
}

/// A state at rest on the seat where the seat force is exactly zero and grows by far less
/// than the rounding of the state (the valve released at p = δ with a compressibility β,
/// the held model at p = 1/a relaxing at a rate, both from 10⁻³⁰⁰ to 10⁻²) never leaves the
/// seat by more than rounding, and the run reaches its end within its step budget. Where the
/// growth is below 10⁻³⁰ per unit time it rests there in a few steps, with one stick at the
/// start and no other event. (A flight leaving at rest and touching at the same instant was
/// a graze, and the graze started the same flight again: the step budget spent at t = 0 for
/// every valve with β q below 2·10⁻²⁵.) Where the force does grow (rates from 10⁻¹⁰ up), the
/// system leaves the seat.
#[test]
fn a_state_resting_on_the_seat_at_zero_force_rests_there_or_leaves_it() {
    fn check<M: ImpactingSystem<3>>(m: &M, y0: [f64; 3], growth: f64, name: &str) {
        let opts = SimOptions {
            max_steps: 100_000,
            ..SimOptions::default()
        };
        let mut rec = Recorder::default();
        let stats = Simulator::new(m, opts)
            .unwrap()
            .run(0.0, y0, 1e4, &mut rec)
            .unwrap();
        assert!(
            !matches!(stats.stop, Stop::Failed(_)) && stats.t_end == 1e4,
            "{name}: {:?} at {}",
            stats.stop,
            stats.t_end
        );
        let (x, v) = (stats.y_end[0], stats.y_end[1]);
        if growth * 1e4 <= 1e-3 * f64::EPSILON * y0[2] {
            // Far below the rounding of p over the whole run: any motion is the flights'
            // error, within ten times the tolerance (1e-10).
            for e in &rec.events {
                let y = match e {
                    Event::Graze { y, .. } | Event::Stick { y, .. } | Event::Maximum { y, .. } => {
                        *y
                    }
                    Event::Release { y, .. } => *y,
                    Event::Impact { before, .. } => *before,
                    other => panic!("{name}: {other:?}"),
                };
                assert!(y[0].abs() <= 1e-9 && y[1].abs() <= 1e-9, "{name}: {e:?}");
            }
            assert!(
                x.abs() <= 1e-9 && v.abs() <= 1e-9,
                "{name}: ends at {x:e}, {v:e}"
            );
        }
        if growth <= 1e-30 {
            assert!(
                rec.events.len() == 1
                    && matches!(rec.events[0], Event::Stick { t, .. } if t == 0.0),
                "{name}: {:?}",
                &rec.events[..3.min(rec.events.len())]
            );
            assert!(stats.steps <= 100, "{name}: {} steps", stats.steps);
            assert_eq!((x, v), (0.0, 0.0), "{name}");
        }
        if growth >= 1e-10 {
            assert!(x > 0.0, "{name}: ends at {x:e}");
        }
    }
    let mut checked = 0;
    for i in 0..200 {
        let rate = 10f64.powf(-300.0 + 298.0 * i as f64 / 199.0);
        let v = Valve::new(ValveParams {
            beta: rate,
            q: 0.5,
            delta: 1.0,
            ..ValveParams::default()
        })
        .unwrap();
        check(
            &v,
            [0.0, 0.0, 1.0],
            rate * 0.5,
            &format!("valve, beta {rate:e}"),
        );
        let held = Held {
            a: 2.0,
            rate,
            target: 1.0,
        };
        check(
            &held,
            [0.0, 0.0, 0.5],
            rate * 0.5,
            &format!("held, rate {rate:e}"),
        );
        checked += 2;
    }
    assert_eq!(checked, 400);
}
