//! Models run backwards ([`poppet::geometry::Reversed`]) on two families: a forward run through
//! impacts, read backwards from its end for the same time, returns to its start; the
//! reversed field's Jacobian is its derivative; the inverse impact law undoes the impact.

use poppet::ball::BouncingBall;
use poppet::geometry::reversed::flip;
use poppet::geometry::{Reversed, Reversible};
use poppet::model::{ImpactingSystem, VectorField};
use poppet::sim::{ChatterMode, Event, Recorder, SimOptions, Simulator};
use poppet::valve::{Valve, ValveParams};

fn options_at(tol: f64) -> SimOptions {
    let mut o = SimOptions::at_tolerance(tol);
    o.chatter = ChatterMode::Resolve;
    o.maxima = false;
    o.velocity_floor = 0.0;
    o.max_events = 1000;
    o
}

/// Runs `model` from `y0` for `t`, then its reversal from the flipped end for `t`: the
/// forward and backward impact counts and the backward end (forward coordinates). `None`
/// when the forward run sticks (the seat forgets how it was reached).
fn there_and_back<M: Reversible<N>, const N: usize>(
    model: &M,
    y0: [f64; N],
    t: f64,
) -> Option<(usize, usize, [f64; N])> {
    there_and_back_at(model, y0, t, 1e-12)
}

/// [`there_and_back`] at tolerance `tol`.
fn there_and_back_at<M: Reversible<N>, const N: usize>(
    model: &M,
    y0: [f64; N],
    t: f64,
    tol: f64,
) -> Option<(usize, usize, [f64; N])> {
    let options = || options_at(tol);
    let mut fwd = Recorder::default();
    let end = Simulator::new(model, options())
        .unwrap()
        .run(0.0, y0, t, &mut fwd)
        .unwrap();
    if fwd
        .events
        .iter()
        .any(|e| !matches!(e, Event::Impact { .. }))
    {
        return None;
    }
    let rev = Reversed::new(model.clone()).unwrap();
    let mut back = Recorder::default();
    let start = Simulator::new(&rev, options())
        .unwrap()
        .run(0.0, flip::<M, N>(&end.y_end), t, &mut back)
        .unwrap();
    let count = |r: &Recorder<N>| {
        r.events
            .iter()
            .filter(|e| matches!(e, Event::Impact { .. }))
            .count()
    };
    Some((count(&fwd), count(&back), flip::<M, N>(&start.y_end)))
}

#[test]
fn a_bouncing_ball_run_backwards_returns_to_its_start() {
    // Dropped from heights 0.5 to 2 with speeds up and down, over 1.5 to 3 time units or to
    // shortly before the bounces accumulate (where flights become shorter than the time's
    // rounding): two or more bounces forwards, the same number backwards, and back to the
    // start.
    let mut cases = 0;
    for (i, r) in [0.5, 0.7, 0.9].into_iter().enumerate() {
        let g = 9.81;
        let b = BouncingBall::new(g, r).unwrap();
        for j in 0..10 {
            let y0: [f64; 2] = [0.5 + 0.15 * j as f64, -2.0 + 0.4 * j as f64];
            // First impact at t1 with speed w; the bounces accumulate 2 r w / (g (1 - r)) later.
            let w = (y0[1] * y0[1] + 2.0 * g * y0[0]).sqrt();
            let t_acc = (y0[1] + w) / g + 2.0 * r * w / (g * (1.0 - r));
            let t = (1.5 + 0.5 * i as f64).min(0.95 * t_acc);
            let (nf, nb, y) = there_and_back(&b, y0, t).expect("a ball never sticks so soon");
            assert!(nf >= 2, "r = {r}, {y0:?}: {nf} bounces");
            assert_eq!(nf, nb, "r = {r}, {y0:?}");
            // Each bounce backwards divides the speed by r: errors grow like r^-n.
            let tol = 1e-8 * r.powi(-(nf as i32));
            assert!(
                (y[0] - y0[0]).abs() < tol && (y[1] - y0[1]).abs() < tol * 10.0,
                "r = {r}: back at {y:?}, started at {y0:?}"
            );
            cases += 1;
        }
    }
    assert_eq!(cases, 30);
}

#[test]
fn the_valve_run_backwards_returns_to_its_start() {
    // The valve at flows where it impacts: from 40 states in flight, a run through impacts
    // (without sticking), read backwards, ends where it began. The valve's damping and its
    // pressure relaxation make the backward flow unstable (errors grow by about 10⁶ over
    // these runs), so the test is one of convergence: the distance from the start falls
    // with the tolerance, by at least a hundred from 1e-8 to 1e-12 (a wrong inverse law
    // or reversed field leaves it at its size).
    let mut checked = 0;
    for (q, delta) in [(2.0, 10.0), (5.0, 10.0), (3.0, 20.0)] {
        let v = Valve::new(ValveParams {
            q,
            delta,
            ..ValveParams::default()
        })
        .unwrap();
        let scale = 1.0 + delta;
        for j in 0..40 {
            let y0 = [
                0.05 + 0.01 * j as f64,
                -0.5 - 0.05 * j as f64,
                delta + (j % 3) as f64 - 1.0,
            ];
            let dist = |y: [f64; 3]| {
                y.iter()
                    .zip(&y0)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            };
            let (Some((nf, nb, y)), Some((nf8, nb8, y8))) = (
                there_and_back_at(&v, y0, 1.5, 1e-12),
                there_and_back_at(&v, y0, 1.5, 1e-8),
            ) else {
                continue;
            };
            if nf == 0 {
                continue;
            }
            let at = format!("q = {q}, δ = {delta}, {y0:?}");
            assert_eq!(nf, nb, "{at}");
            if (nf8, nb8) != (nf, nf) {
                // The loose run has another impact count (an orbit near grazing, or the
                // backward run's error grown past a contact): no convergence to measure.
                continue;
            }
            let (e12, e8) = (dist(y), dist(y8));
            assert!(
                e12 < 1e-5 * scale && (e12 < 1e-2 * e8 || e12 < 1e-10 * scale),
                "{at}: back to within {e12:e} at 1e-12, {e8:e} at 1e-8 ({nf} impacts)"
            );
            checked += 1;
        }
    }
    assert!(checked >= 30, "{checked} runs with impacts");
}

#[test]
fn the_reversed_field_has_its_jacobian_and_undoes_the_impact() {
    let v = Valve::new(ValveParams::default()).unwrap();
    let rv = Reversed::new(v).unwrap();
    let b = BouncingBall::new(9.81, 0.8).unwrap();
    let rb = Reversed::new(b).unwrap();
    for k in 0..50 {
        let s = k as f64 / 50.0;
        let z = [0.3 * s, 1.0 - 2.0 * s, 5.0 + 10.0 * s];
        let j = rv.jacobian(&z);
        for c in 0..3 {
            let h = 1e-6 * (1.0 + z[c].abs());
            let (mut a, mut m) = (z, z);
            a[c] += h;
            m[c] -= h;
            let (fa, fm) = (rv.rhs(&a), rv.rhs(&m));
            for r in 0..3 {
                let fd = (fa[r] - fm[r]) / (2.0 * h);
                assert!(
                    (fd - j[r][c]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "{z:?} [{r}][{c}]"
                );
            }
        }
        // Reversed time: the same velocity field with the time and the velocity flipped.
        let f = v.rhs(&flip::<Valve, 3>(&z));
        let g = rv.rhs(&z);
        assert_eq!(g, [-f[0], f[1], -f[2]]);
        // The inverse law undoes the impact, forwards and in reversed coordinates.
        let before = [0.0, -0.1 - s, 5.0 + s];
        assert!((v.inverse_impact(&v.impact(&before))[1] - before[1]).abs() < 1e-15);
        let zb = [0.0, -0.1 - s];
        let back = b.impact(&flip::<BouncingBall, 2>(&rb.impact(&zb)));
        assert!((flip::<BouncingBall, 2>(&back)[1] - zb[1]).abs() < 1e-15);
    }
    // Plastic impacts cannot be reversed.
    let plastic = Valve::new(ValveParams {
        r: 0.0,
        ..ValveParams::default()
    })
    .unwrap();
    assert!(Reversed::new(plastic).is_err());
    assert!(Reversed::new(BouncingBall::new(9.81, 0.0).unwrap()).is_err());
}
