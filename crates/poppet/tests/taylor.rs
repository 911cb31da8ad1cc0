//! The Taylor stepper for free flights, against closed forms and against DOP853: its steps on
//! the harmonic oscillator (error bounded by its own truncation control, step counts that
//! scale as the order says), its polynomial's derivative, and the hybrid simulator on the
//! valve with either stepper (the same impacts at the same times over a grid of flows, and
//! the first contact of a flight from rest just above the seat, where a long step dips
//! through the seat and back between its samples).

use poppet::flow::{Field, Interpolant, Method, SeriesField, Step, StepperOptions, Taylor, Vector};
use poppet::sim::{ChatterMode, Event, Recorder, SimOptions, Simulator};
use poppet::valve::{Valve, ValveParams};

/// x'' = -x, with its series from the recursion c[k+1] = f(c[k]) / (k + 1) of a linear field.
struct Oscillator;

impl Field<[f64; 2]> for Oscillator {
    fn eval(&self, y: &[f64; 2]) -> Option<[f64; 2]> {
        Some([y[1], -y[0]])
    }
}

impl SeriesField<2> for Oscillator {
    fn series<const K: usize>(&self, y: &[f64; 2], c: &mut [[f64; 2]; K]) -> bool {
        c[0] = *y;
        for k in 0..K - 1 {
            let inv = 1.0 / (k + 1) as f64;
            c[k + 1] = [c[k][1] * inv, -c[k][0] * inv];
        }
        true
    }
}

fn opts(tol: f64) -> StepperOptions {
    StepperOptions {
        rtol: tol,
        atol: tol,
        ..StepperOptions::default()
    }
}

/// Taylor steps from (1, 0) to t: the end state, the steps and the largest step.
fn oscillate(tol: f64, t_end: f64) -> ([f64; 2], u64, f64) {
    let mut st = Taylor::<2>::new(opts(tol));
    let (mut t, mut y) = (0.0, [1.0, 0.0]);
    let mut h_max: f64 = 0.0;
    while t < t_end {
        let fy = Oscillator.eval(&y).unwrap();
        let step: Step<[f64; 2]> = st.advance(&Oscillator, t, &y, &fy, t_end).unwrap().unwrap();
        h_max = h_max.max(step.h);
        t = if step.t1() >= t_end { t_end } else { step.t1() };
        y = step.y1;
    }
    (y, st.accepted, h_max)
}

#[test]
fn taylor_steps_on_the_oscillator_keep_their_truncation_bound_and_scale_with_the_order() {
    let t_end = 50.0;
    let mut steps = Vec::new();
    for tol in [1e-8, 1e-10, 1e-12] {
        let (y, n, h_max) = oscillate(tol, t_end);
        let err = (y[0] - t_end.cos()).abs().max((y[1] + t_end.sin()).abs());
        // Each step's neglected terms are below tol (|y| <= 1, so the scale is at most 2 tol);
        // on a rotation errors add up without growth: at most the steps times that.
        assert!(
            err <= n as f64 * 2.0 * tol,
            "tol {tol}: error {err:e} after {n} steps"
        );
        // The steps are long: for 16 terms the last term reaches tol at h = (15! tol)^(1/15).
        let expect = (1.307_674_368e12 * tol).powf(1.0 / 15.0);
        assert!(h_max <= 1.0001 * expect, "tol {tol}: h {h_max} > {expect}");
        assert!(h_max >= 0.5 * expect, "tol {tol}: h {h_max} << {expect}");
        steps.push(n as f64);
    }
    // Steps scale as tol^(-1/15): a factor 100^(1/15) = 1.36 per two digits.
    for w in steps.windows(2) {
        let ratio = w[1] / w[0];
        assert!((ratio - 1.359).abs() < 0.05, "steps {steps:?}");
    }
}

#[test]
fn a_taylor_steps_polynomial_ends_at_the_step_and_its_derivative_is_the_field() {
    let mut st = Taylor::<2>::new(opts(1e-10));
    let y = [0.3, -0.8];
    let fy = Oscillator.eval(&y).unwrap();
    let step = st
        .advance(&Oscillator, 2.0, &y, &fy, 10.0)
        .unwrap()
        .unwrap();
    let p = st.dense(&step);
    assert_eq!(p.t0(), 2.0);
    let end = p.eval(1.0);
    for i in 0..2 {
        assert!((end[i] - step.y1[i]).abs() < 1e-15);
        assert_eq!(p.eval(0.0)[i], y[i]);
    }
    for th in [0.0, 0.1, 0.37, 0.8, 1.0] {
        let z = p.eval(th);
        let (x, dx) = p.component(0, th);
        let (v, dv) = p.component(1, th);
        assert!((x - z[0]).abs() < 1e-15 && (v - z[1]).abs() < 1e-15);
        // On the polynomial of x'' = -x, x' = v and v' = -x to the truncation.
        assert!((dx - v).abs() < 1e-9 && (dv + x).abs() < 1e-9, "theta {th}");
        // The exact flow through y at the time of theta.
        let s = th * step.h;
        let exact = [
            y[0] * s.cos() + y[1] * s.sin(),
            -y[0] * s.sin() + y[1] * s.cos(),
        ];
        assert!((z[0] - exact[0]).abs() < 1e-10 && (z[1] - exact[1]).abs() < 1e-10);
        // The step's second-derivative bound holds along it.
        assert!(dv.abs() <= st.second_derivative_bound(1, step.h) + 1e-12);
    }
    assert!(step.y1.all_finite());
}

fn valve(q: f64, delta: f64) -> Valve {
    Valve::new(ValveParams {
        q,
        delta,
        ..ValveParams::default()
    })
    .unwrap()
}

/// A run's events with Taylor flights or with DOP853 (checking that Taylor steps were taken).
fn events(v: &Valve, y0: [f64; 3], t_end: f64, tol: f64, m: Method) -> Vec<Event<3>> {
    let mut o = SimOptions::at_tolerance(tol);
    o.flights = m;
    o.maxima = false;
    o.chatter = ChatterMode::Sum { tol: 1e-11 };
    let mut rec = Recorder::default();
    let s = Simulator::new(v, o)
        .unwrap()
        .run(0.0, y0, t_end, &mut rec)
        .unwrap();
    if m == Method::Taylor {
        assert!(s.series_steps > 0);
    }
    rec.events
}

/// The impacts and grazes of a run before its first chatter sequence or sticking, as (time,
/// velocity before).
fn contacts(v: &Valve, y0: [f64; 3], t_end: f64, tol: f64, m: Method) -> Vec<(f64, f64)> {
    events(v, y0, t_end, tol, m)
        .iter()
        .map_while(|e| match e {
            Event::Impact { t, before, .. } => Some((*t, before[1])),
            Event::Graze { t, .. } => Some((*t, 0.0)),
            _ => None,
        })
        .collect()
}

#[test]
fn the_valve_impacts_alike_with_either_stepper_over_a_grid_of_flows() {
    // δ = 10, q from 0.6 to 9.5 (below the Hopf point 8.49 impacting, some of it chaotic;
    // above it the stable equilibrium), 120 values, up to t = 25 (or to the first chatter):
    // with either stepper at 1e-12 the impacts are those of DOP853 at 1e-14 in number, and
    // their times are as close to it with Taylor flights as with DOP853 (within twice its
    // distance, or 1e-9).
    let (mut compared, mut closer) = (0, 0);
    for j in 0..120 {
        let q = 0.6 + (9.5 - 0.6) * j as f64 / 119.0;
        let v = valve(q, 10.0);
        let y0 = [0.1, 0.0, 10.0];
        let r = contacts(&v, y0, 25.0, 1e-14, Method::Dop853);
        let distance = |m| {
            let c = contacts(&v, y0, 25.0, 1e-12, m);
            assert_eq!(c.len(), r.len(), "q = {q}, {m:?}");
            c.iter()
                .zip(&r)
                .map(|(a, b)| (a.0 - b.0).abs())
                .fold(0.0, f64::max)
        };
        let (d, t) = (distance(Method::Dop853), distance(Method::Taylor));
        assert!(t <= 2.0 * d + 1e-9, "q = {q}: dop853 {d:e}, taylor {t:e}");
        closer += usize::from(t <= d);
        compared += r.len();
    }
    eprintln!("{compared} impacts; Taylor closer to the reference at {closer} of 120 flows");
    assert!(compared > 500, "{compared} contacts");
}

#[test]
fn a_flight_from_rest_just_above_the_seat_finds_its_first_contact_with_either_stepper() {
    // At rest at height z above the seat with the pressure below the spring force: the valve
    // falls while the pressure rises, and the smooth flow (without the seat) dips below it and
    // comes back within a small fraction of the first step, or turns just above it (the
    // grazing boundary lies inside the grid). The first contact, or none, is that of DOP853
    // with steps of at most 1e-5 (sampled every 1.25e-6), with both steppers at their own
    // step lengths; for the lowest starts it is the root of the fall's cubic Taylor
    // polynomial z + a t²/2 + j t³/6 (acceleration a, jerk j).
    use poppet::model::VectorField;
    let v = valve(0.1, 10.0);
    let first = |y0: [f64; 3], m, max_step: f64| {
        let mut o = SimOptions::at_tolerance(1e-12);
        o.flights = m;
        o.maxima = false;
        o.stepper.max_step = max_step;
        let mut rec = Recorder::default();
        Simulator::new(&v, o)
            .unwrap()
            .run(0.0, y0, 0.02, &mut rec)
            .unwrap();
        match rec.events.first() {
            Some(Event::Impact { t, .. }) | Some(Event::Stick { t, .. }) => Some(*t),
            Some(Event::Chatter { t_start, .. }) => Some(*t_start),
            None => None,
            e => panic!("{y0:?}: first event {e:?}"),
        }
    };
    let (mut hits, mut misses, mut cubic) = (0, 0, 0);
    for i in 0..40 {
        let z = 1e-12 * 10f64.powf(i as f64 * 6.0 / 39.0);
        for y3 in [9.9, 9.99, 9.999] {
            let y0 = [z, 0.0, y3];
            let reference = first(y0, Method::Dop853, 1e-5);
            for m in [Method::Dop853, Method::Taylor] {
                let t = first(y0, m, f64::INFINITY);
                match (reference, t) {
                    (Some(r), Some(t)) => assert!((r - t).abs() < 1e-9, "z = {z:e}, y3 = {y3}"),
                    (None, None) => {}
                    _ => panic!("z = {z:e}, y3 = {y3}, {m:?}: {t:?}, reference {reference:?}"),
                }
            }
            let Some(r) = reference else {
                misses += 1;
                continue;
            };
            hits += 1;
            let f = v.rhs(&y0);
            let jac = v.jacobian(&y0);
            let (a, j) = (f[1], (0..3).map(|k| jac[1][k] * f[k]).sum::<f64>());
            if z <= 1e-9 && r < 0.1 * (-a / j) {
                // Newton on the cubic from the constant-acceleration fall.
                let mut t = (2.0 * z / -a).sqrt();
                for _ in 0..50 {
                    let p = z + a * t * t / 2.0 + j * t.powi(3) / 6.0;
                    t -= p / (a * t + j * t * t / 2.0);
                }
                assert!(
                    (r / t - 1.0).abs() < 1e-3,
                    "z = {z:e}, y3 = {y3}: {r} vs {t}"
                );
                cubic += 1;
            }
        }
    }
    assert!(
        hits > 20 && misses > 20 && cubic > 10,
        "{hits} {misses} {cubic}"
    );
}

/// [`Oscillator`] counting its field evaluations and series.
#[derive(Default)]
struct CountingOscillator {
    evals: std::cell::Cell<u64>,
    series: std::cell::Cell<u64>,
}

impl Field<[f64; 2]> for CountingOscillator {
    fn eval(&self, y: &[f64; 2]) -> Option<[f64; 2]> {
        self.evals.set(self.evals.get() + 1);
        Oscillator.eval(y)
    }
}

impl SeriesField<2> for CountingOscillator {
    fn series<const K: usize>(&self, y: &[f64; 2], c: &mut [[f64; 2]; K]) -> bool {
        self.series.set(self.series.get() + 1);
        Oscillator.series(y, c)
    }
}

#[test]
fn a_taylor_stepper_counts_its_series_and_evaluations_and_keeps_its_order() {
    // The number of terms is one of 12, 16, 20, 24, 28 (a request clamped to that range and
    // rounded down to a multiple of four); each step computes one series and evaluates the
    // field once at its end.
    for (asked, terms) in [
        (1, 12),
        (12, 12),
        (15, 12),
        (16, 16),
        (22, 20),
        (24, 24),
        (99, 28),
    ] {
        let f = CountingOscillator::default();
        let mut st = Taylor::<2>::with_terms(opts(1e-10), asked);
        assert_eq!(st.terms(), terms, "asked for {asked}");
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        while t < 10.0 {
            let fy = Oscillator.eval(&y).unwrap();
            let step = st.advance(&f, t, &y, &fy, 10.0).unwrap().unwrap();
            t = if step.t1() >= 10.0 { 10.0 } else { step.t1() };
            y = step.y1;
        }
        assert_eq!(st.series, f.series.get(), "{terms} terms");
        assert_eq!(st.nfev, f.evals.get());
        assert_eq!(st.series, st.accepted);
        assert_eq!(st.nfev, st.accepted + st.rejected);
        // The end state to the tolerance (the oscillator's closed form), whatever the order.
        assert!((y[0] - 10f64.cos()).abs() < 1e-8 && (y[1] + 10f64.sin()).abs() < 1e-8);
    }
}

#[test]
fn a_taylor_step_is_as_long_as_its_last_two_coefficients_allow() {
    // Jorba & Zou's rule with K terms: h = min(ρ_{K-1}^(-1/(K-1)), ρ_{K-2}^(-1/(K-2))), ρ_j the
    // largest |c_j,i| / (atol + rtol |y_i|). On the oscillator through (A cos φ, -A sin φ) the
    // coefficients are closed forms, c_j = (A cos(φ + jπ/2), -A sin(φ + jπ/2)) / j!. Over
    // amplitudes, phases, tolerances and orders.
    let mut checked = 0;
    for amp in [1e-3, 1.0, 1e3] {
        for phi in [0.0, 0.4, 1.3, 2.9] {
            for (rtol, atol) in [(1e-10, 1e-10), (1e-8, 1e-12), (1e-12, 1e-6)] {
                for terms in [12, 16, 20, 24, 28] {
                    let opts = StepperOptions {
                        rtol,
                        atol,
                        ..StepperOptions::default()
                    };
                    let y = [amp * f64::cos(phi), -amp * f64::sin(phi)];
                    let mut st = Taylor::<2>::with_terms(opts, terms);
                    let fy = Oscillator.eval(&y).unwrap();
                    let step = st.advance(&Oscillator, 0.0, &y, &fy, 1e9).unwrap().unwrap();
                    let rho = |j: usize| {
                        let fact: f64 = (1..=j).map(|i| i as f64).product();
                        let angle = phi + j as f64 * std::f64::consts::FRAC_PI_2;
                        let c = [amp * angle.cos() / fact, -amp * angle.sin() / fact];
                        (0..2)
                            .map(|i| c[i].abs() / (atol + rtol * y[i].abs()))
                            .fold(0.0, f64::max)
                    };
                    let (k1, k2) = (terms - 1, terms - 2);
                    let want = rho(k1)
                        .powf(-1.0 / k1 as f64)
                        .min(rho(k2).powf(-1.0 / k2 as f64));
                    assert!(
                        (step.h - want).abs() <= 1e-12 * want,
                        "A {amp}, φ {phi}, tol ({rtol:e}, {atol:e}), {terms} terms: {} vs {want}",
                        step.h
                    );
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 180);
}

#[test]
fn a_taylor_steps_second_derivative_bound_is_the_sum_over_its_terms() {
    // Σ_{j>=2} j (j-1) |c_j,i| h^(j-2) over the step's terms, from the closed-form coefficients
    // of the oscillator; it bounds |y_i''| over the step (sampled at 65 points).
    for amp in [1e-3, 1.0, 1e3] {
        for phi in [0.0, 0.4, 1.3] {
            for terms in [12, 16, 28] {
                let y = [amp * f64::cos(phi), -amp * f64::sin(phi)];
                let mut st = Taylor::<2>::with_terms(opts(1e-10), terms);
                let fy = Oscillator.eval(&y).unwrap();
                let step = st.advance(&Oscillator, 0.0, &y, &fy, 1e9).unwrap().unwrap();
                let h = step.h;
                for i in 0..2 {
                    let coefficient = |j: usize| {
                        let fact: f64 = (1..=j).map(|m| m as f64).product();
                        let angle = phi + j as f64 * std::f64::consts::FRAC_PI_2;
                        let c = [amp * angle.cos() / fact, -amp * angle.sin() / fact];
                        c[i]
                    };
                    let want: f64 = (2..terms)
                        .map(|j| (j * (j - 1)) as f64 * coefficient(j).abs() * h.powi(j as i32 - 2))
                        .sum();
                    let b = st.second_derivative_bound(i, h);
                    assert!(
                        (b - want).abs() <= 1e-12 * want,
                        "A {amp}, φ {phi}, {terms} terms, component {i}: {b} vs {want}"
                    );
                    // y'' = -y: |y_i''| over the step is the amplitude's projection.
                    let worst = (0..=64)
                        .map(|s| {
                            let t = h * s as f64 / 64.0;
                            let yy = [amp * (phi + t).cos(), -amp * (phi + t).sin()];
                            yy[i].abs()
                        })
                        .fold(0.0, f64::max);
                    assert!(b >= worst * (1.0 - 1e-12), "{b} < {worst}");
                }
            }
        }
    }
}

#[test]
fn a_taylor_step_shorter_than_min_step_fails_unless_it_is_the_last() {
    // The oscillator's series allows steps of about 2 at 1e-10 with 16 terms: with min_step
    // 5 the step underflows; a last step cut short by t_max is taken however short.
    let y = [1.0, 0.0];
    let fy = Oscillator.eval(&y).unwrap();
    let coarse = StepperOptions {
        min_step: 5.0,
        ..opts(1e-10)
    };
    let mut st = Taylor::<2>::new(coarse);
    assert!(matches!(
        st.advance(&Oscillator, 0.0, &y, &fy, 100.0),
        Err(poppet::Error::StepSizeUnderflow { .. })
    ));
    for t_max in [1e-3, 0.5, 1.0] {
        let mut st = Taylor::<2>::new(coarse);
        let step = st
            .advance(&Oscillator, 0.0, &y, &fy, t_max)
            .unwrap()
            .unwrap();
        assert_eq!(step.h, t_max);
        assert!((step.y1[0] - t_max.cos()).abs() < 1e-12);
    }
    // With the default min_step the same step is taken.
    let mut st = Taylor::<2>::new(opts(1e-10));
    let step = st
        .advance(&Oscillator, 0.0, &y, &fy, 100.0)
        .unwrap()
        .unwrap();
    assert!(step.h > 1.0 && step.h < 5.0, "{}", step.h);
}

#[test]
fn a_taylor_step_ending_outside_the_domain_is_halved_until_it_ends_inside() {
    // The oscillator from (1, 0) with its field undefined for y2 < -0.5: the series' step
    // (about 2) ends at y2 = -sin h < -0.5, and so does half of it; a quarter ends inside.
    struct Guarded;
    impl Field<[f64; 2]> for Guarded {
        fn eval(&self, y: &[f64; 2]) -> Option<[f64; 2]> {
            (y[1] >= -0.5).then(|| Oscillator.eval(y).unwrap())
        }
    }
    impl SeriesField<2> for Guarded {
        fn series<const K: usize>(&self, y: &[f64; 2], c: &mut [[f64; 2]; K]) -> bool {
            Oscillator.series(y, c)
        }
    }
    let y = [1.0, 0.0];
    let fy = Oscillator.eval(&y).unwrap();
    let full = Taylor::<2>::new(opts(1e-10))
        .advance(&Oscillator, 0.0, &y, &fy, 100.0)
        .unwrap()
        .unwrap()
        .h;
    assert!(-full.sin() < -0.5 && -(0.5 * full).sin() < -0.5 && -(0.25 * full).sin() >= -0.5);
    let mut st = Taylor::<2>::new(opts(1e-10));
    let step = st.advance(&Guarded, 0.0, &y, &fy, 100.0).unwrap().unwrap();
    assert_eq!(step.h, 0.25 * full);
    assert_eq!((st.rejected, st.accepted), (2, 1));
    assert!((step.y1[1] + step.h.sin()).abs() < 1e-12);
}

#[test]
fn a_flight_stepper_bounds_the_acceleration_of_its_taylor_steps_only() {
    // After a Taylor step the flight stepper offers that step's second-derivative bound (the
    // contact scan halves with it); after a DOP853 step, none (the scan estimates one from the
    // step's ends). The field without a series at y takes DOP853 steps under either method.
    use poppet::flow::FlightStepper;
    struct NoSeries;
    impl Field<[f64; 2]> for NoSeries {
        fn eval(&self, y: &[f64; 2]) -> Option<[f64; 2]> {
            Oscillator.eval(y)
        }
    }
    impl SeriesField<2> for NoSeries {
        fn series<const K: usize>(&self, _: &[f64; 2], _: &mut [[f64; 2]; K]) -> bool {
            false
        }
    }
    let y = [0.3, -0.8];
    let fy = Oscillator.eval(&y).unwrap();
    for method in [Method::Auto, Method::Taylor, Method::Dop853] {
        let mut fs = FlightStepper::<2>::new(opts(1e-10), method);
        let step = fs.advance(&Oscillator, 0.0, &y, &fy, 0.1, 100.0).unwrap();
        let mut alone = Taylor::<2>::new(opts(1e-10));
        let same = alone
            .advance(&Oscillator, 0.0, &y, &fy, 100.0)
            .unwrap()
            .unwrap();
        for i in 0..2 {
            let want = (method != Method::Dop853).then(|| {
                assert_eq!(step.h, same.h);
                alone.second_derivative_bound(i, same.h)
            });
            assert_eq!(fs.series_bound(&step, i), want, "{method:?}, component {i}");
        }
        let step = fs.advance(&NoSeries, 0.0, &y, &fy, 0.1, 100.0).unwrap();
        assert_eq!(fs.series_bound(&step, 0), None, "{method:?}");
    }
}
