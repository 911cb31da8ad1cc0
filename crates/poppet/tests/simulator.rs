//! The hybrid simulator on the valve: the seat physics against closed forms, tolerance
//! convergence of event times, a contact hidden inside one step, chatter map against
//! resolved chatter, and random runs that must stay physical.

use poppet::flow::{integrate, Dop853, StepperOptions};
use poppet::model::{ImpactingSystem, Valve, ValveParams};
use poppet::sim::{ChatterMode, Event, Recorder, Sampling, SimOptions, Simulator, Stop};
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
    let mut o = SimOptions::default();
    o.stepper.rtol = rtol;
    o.stepper.atol = rtol;
    o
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
                assert!((y[2] - v.p.delta).abs() <= 1e-12 * v.p.delta, "released at y3 = {}", y[2]);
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
    // Right after the release the lift is cubic in time: y1 ~ beta q t^3 / 6.
    let first = rec
        .samples
        .iter()
        .find(|(t, y)| *t > tr && y[0] > 0.0)
        .expect("samples after release");
    let dt = first.0 - tr;
    let cubic = v.p.beta * v.p.q * dt.powi(3) / 6.0;
    assert!((first.1[0] / cubic - 1.0).abs() < 1e-2 || dt > 0.1, "lift {} vs cubic {cubic}", first.1[0]);
    assert!(rec.events[2..].iter().all(|e| e.kind() != "impact" || e.time_state().0 > tr + 0.05));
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
    let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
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
    assert_eq!(naive_contacts, 0, "the test case must hide the contact inside a step");
    let rec = run(&v, opts, y0, 0.5);
    let imp = rec.impacts();
    assert!(!imp.is_empty(), "the contact was missed");
    // Independent check: the same run with a small maximum step.
    let mut fine = tol(1e-12);
    fine.stepper.max_step = 1e-4;
    let reference = run(&v, fine, y0, 0.5).impacts();
    assert!((imp[0].0 - reference[0].0).abs() < 1e-9, "{} vs {}", imp[0].0, reference[0].0);
    assert!((imp[0].1[1] - reference[0].1[1]).abs() < 1e-8);
}

#[test]
fn chatter_map_agrees_with_resolved_chatter_within_its_error_estimate() {
    let v = valve(0.1, 20.0);
    let sum = tol(1e-12);
    let mut resolve = tol(1e-12);
    resolve.chatter = ChatterMode::Resolve;
    resolve.velocity_floor = 1e-12;
    let a = run(&v, sum, [0.1, 0.0, 20.0], 30.0);
    let b = run(&v, resolve, [0.1, 0.0, 20.0], 30.0);
    let sticks = |r: &Recorder<3>| -> Vec<(f64, f64)> {
        r.events
            .iter()
            .filter_map(|e| match e {
                Event::Stick { t, error, .. } => Some((*t, *error)),
                _ => None,
            })
            .collect()
    };
    let (sa, sb) = (sticks(&a), sticks(&b));
    assert!(!a.of_kind("chatter").is_empty(), "the chatter map was not used");
    assert!(b.of_kind("chatter").is_empty());
    assert_eq!(sa.len(), sb.len());
    assert!(sa.len() >= 3);
    for (i, ((ta, ea), (tb, eb))) in sa.iter().zip(&sb).enumerate() {
        // Both runs share the integration up to the chatter; the integrator's own event
        // error at these tolerances is far below 1e-10.
        let bound = ea + eb + 1e-10 * (1.0 + i as f64);
        assert!(
            (ta - tb).abs() <= bound,
            "stick {i}: summed {ta} vs resolved {tb}: difference {:e} > {bound:e}",
            (ta - tb).abs()
        );
    }
}

#[test]
fn sticking_time_is_insensitive_to_the_chatter_tolerance() {
    // The accumulation time does not depend on where the map takes over, to its estimate.
    let v = valve(0.1, 20.0);
    let mut a = tol(1e-12);
    a.chatter = ChatterMode::Sum { tol: 1e-9 };
    let mut b = tol(1e-12);
    b.chatter = ChatterMode::Sum { tol: 1e-13 };
    let first_stick = |r: &Recorder<3>| {
        r.events
            .iter()
            .find_map(|e| match e {
                Event::Stick { t, error, .. } => Some((*t, *error)),
                _ => None,
            })
            .unwrap()
    };
    let (ta, ea) = first_stick(&run(&v, a, [0.1, 0.0, 20.0], 10.0));
    let (tb, eb) = first_stick(&run(&v, b, [0.1, 0.0, 20.0], 10.0));
    assert!((ta - tb).abs() <= ea + eb + 1e-10, "{ta} vs {tb} ({ea:e}, {eb:e})");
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
