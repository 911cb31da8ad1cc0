#![allow(clippy::needless_range_loop)]
//! The DOP853 stepper: measured convergence orders of the step and of the dense output, and the
//! variational equations against finite differences of the flow.

mod common;

use poppet::flow::{integrate, variational_rhs, Dop853, StepperOptions, Tangent};
use poppet::model::VectorField;
use poppet::valve::Valve;

/// Harmonic oscillator with a known solution: y = (cos t, -sin t).
fn osc(y: &[f64; 2]) -> Option<[f64; 2]> {
    Some([y[1], -y[0]])
}

fn fixed_steps(n: usize, t1: f64) -> [f64; 2] {
    let mut st: Dop853<[f64; 2]> = Dop853::new(StepperOptions::default());
    let h = t1 / n as f64;
    let mut y = [1.0, 0.0];
    for _ in 0..n {
        let fy = osc(&y).unwrap();
        let (y1, _, _) = st.attempt(&osc, &y, &fy, h).unwrap();
        y = y1;
    }
    y
}

#[test]
fn step_converges_with_order_eight() {
    let t1: f64 = 4.0;
    let exact = [t1.cos(), -t1.sin()];
    let err = |n| {
        let y = fixed_steps(n, t1);
        ((y[0] - exact[0]).powi(2) + (y[1] - exact[1]).powi(2)).sqrt()
    };
    // Step counts chosen so errors stay well above round-off.
    let (e1, e2) = (err(8), err(16));
    let order = (e1 / e2).log2();
    assert!(
        (7.5..8.7).contains(&order),
        "measured order {order} ({e1:e}, {e2:e})"
    );
}

#[test]
fn dense_output_has_order_seven() {
    // Local interpolation error at mid-step from exact data: O(h^8) for a 7th-order interpolant.
    let local = |h: f64| {
        let (step, mut st, _) = common::one_step(&osc, [1.0, 0.0], h);
        let d = st.dense(&osc, &step).unwrap();
        let th = 0.37;
        let v = d.eval(th);
        let t = d.time(th);
        ((v[0] - t.cos()).powi(2) + (v[1] + t.sin()).powi(2)).sqrt()
    };
    let (e1, e2) = (local(1.6), local(0.8));
    let slope = (e1 / e2).log2();
    assert!(
        (7.4..8.8).contains(&slope),
        "local dense error slope {slope} ({e1:e}, {e2:e})"
    );
}

#[test]
fn dense_output_derivative_matches_vector_field() {
    let valve = Valve::default();
    let f = |y: &[f64; 3]| Some(valve.rhs(y));
    let mut st: Dop853<[f64; 3]> = Dop853::new(StepperOptions::default());
    let y = [1.0, 0.5, 12.0];
    let fy = valve.rhs(&y);
    let step = st.advance(&f, 0.0, &y, &fy, 0.05, 1.0).unwrap();
    let d = st.dense(&f, &step).unwrap();
    for th in [0.0, 0.3, 0.71, 1.0] {
        let yt = d.eval(th);
        let ft = valve.rhs(&yt);
        for (i, fi) in ft.iter().enumerate() {
            let (_, der) = d.component(i, th);
            assert!(
                (der - fi).abs() < 1e-7 * (1.0 + fi.abs()),
                "comp {i} at {th}: {der} vs {fi}"
            );
        }
    }
}

#[test]
fn state_transition_matrix_matches_finite_differences() {
    let valve = Valve::default();
    let opts = StepperOptions {
        rtol: 1e-12,
        atol: 1e-12,
        ..StepperOptions::default()
    };
    let y0 = [1.5, 0.3, 11.0];
    let t1 = 0.8;
    let tangent = |s: &Tangent<3>| Some(variational_rhs(&valve, s));
    let (end, _) = integrate(&tangent, 0.0, Tangent::identity(y0), t1, opts).unwrap();
    let plain = |y: &[f64; 3]| Some(valve.rhs(y));
    for j in 0..3 {
        let eps = 1e-5;
        let (mut yp, mut ym) = (y0, y0);
        yp[j] += eps;
        ym[j] -= eps;
        let (ep, _) = integrate(&plain, 0.0, yp, t1, opts).unwrap();
        let (em, _) = integrate(&plain, 0.0, ym, t1, opts).unwrap();
        for i in 0..3 {
            let fd = (ep[i] - em[i]) / (2.0 * eps);
            assert!(
                (fd - end.phi[i][j]).abs() < 1e-6 * (1.0 + fd.abs()),
                "phi[{i}][{j}] = {} vs finite difference {fd}",
                end.phi[i][j]
            );
        }
    }
}

/// The dense output of a step of the variational system interpolates the transition matrix
/// as well as the state: every one of its N + N^2 components (the state, then the matrix by
/// rows) inside the step against the flow integrated to that time.
#[test]
fn dense_output_of_a_tangent_step_interpolates_the_transition_matrix() {
    use poppet::flow::Vector;
    let valve = Valve::default();
    let tangent = |s: &Tangent<3>| Some(variational_rhs(&valve, s));
    let opts = StepperOptions::default();
    let s0 = Tangent::identity([1.5, 0.3, 11.0]);
    let f0 = tangent(&s0).unwrap();
    let mut st: Dop853<Tangent<3>> = Dop853::new(opts);
    let step = st.advance(&tangent, 0.0, &s0, &f0, 0.2, 1.0).unwrap();
    let dense = st.dense(&tangent, &step).unwrap();
    assert_eq!(Tangent::<3>::LEN, 12);
    for (i, row) in step.y1.phi.iter().enumerate() {
        assert_eq!(step.y1.get(i), step.y1.y[i]);
        for (j, &v) in row.iter().enumerate() {
            assert_eq!(step.y1.get(3 + 3 * i + j), v);
        }
    }
    let fine = StepperOptions {
        rtol: 1e-13,
        atol: 1e-13,
        ..opts
    };
    for theta in [0.3, 0.7, 1.0] {
        let (exact, _) = integrate(&tangent, 0.0, s0, theta * step.h, fine).unwrap();
        for i in 0..Tangent::<3>::LEN {
            let (v, _) = dense.component(i, theta);
            let e = exact.get(i);
            assert!(
                (v - e).abs() < 1e-8 * (1.0 + e.abs()),
                "component {i} at {theta}: {v} vs {e}"
            );
        }
    }
}

/// A tangent step is refused when any component is not finite: the state's or the transition
/// matrix's alone.
#[test]
fn a_tangent_step_with_a_non_finite_component_is_refused() {
    use poppet::flow::Vector;
    let s0 = Tangent::identity([1.0, 0.0]);
    for bad in 0..Tangent::<2>::LEN {
        // The oscillator's variational field, with one component of the field poisoned away
        // from the start.
        let f = |s: &Tangent<2>| {
            let mut d = Tangent::<2>::zero();
            d.y = [s.y[1], -s.y[0]];
            for j in 0..2 {
                d.phi[0][j] = s.phi[1][j];
                d.phi[1][j] = -s.phi[0][j];
            }
            if s.y[0] < 0.9999 {
                match bad {
                    0 | 1 => d.y[bad] = f64::NAN,
                    k => d.phi[(k - 2) / 2][(k - 2) % 2] = f64::INFINITY,
                }
            }
            Some(d)
        };
        let f0 = f(&s0).unwrap();
        assert!(f0.all_finite());
        let mut st: Dop853<Tangent<2>> = Dop853::new(StepperOptions::default());
        assert!(st.attempt(&f, &s0, &f0, 0.1).is_none(), "component {bad}");
        // Where nothing is poisoned, the same step is taken.
        assert!(st.attempt(&f, &s0, &f0, 1e-3).is_some(), "component {bad}");
    }
}

#[test]
fn stage_outside_domain_rejects_the_step_instead_of_failing() {
    // No inflow, pressure close to zero, valve open: trial stages take y3 below zero.
    let valve = Valve::new(poppet::valve::ValveParams {
        q: 0.0,
        ..Default::default()
    })
    .unwrap();
    let f = |y: &[f64; 3]| {
        if valve.in_domain(y) {
            Some(valve.rhs(y))
        } else {
            None
        }
    };
    let mut st: Dop853<[f64; 3]> = Dop853::new(StepperOptions::default());
    let y = [3.0, 0.0, 0.01];
    let fy = valve.rhs(&y);
    let step = st
        .advance(&f, 0.0, &y, &fy, 1.0, 10.0)
        .expect("a step is found");
    assert!(step.y1[2] > 0.0 && step.y1.iter().all(|v| v.is_finite()));
    assert!(st.rejected > 0);
}

#[test]
fn a_step_whose_end_field_is_not_finite_is_refused() {
    // x' = 1 with a pole at the end of a step of 0.3 from 0 (where no stage lands): the new
    // state is finite, its field is not.
    let f = |_: &[f64; 1]| Some([1.0]);
    let mut st: Dop853<[f64; 1]> = Dop853::new(StepperOptions::default());
    let (y1, _, _) = st.attempt(&f, &[0.0], &[1.0], 0.3).unwrap();
    let pole = y1[0];
    let g = |y: &[f64; 1]| Some([if y[0] == pole { f64::INFINITY } else { 1.0 }]);
    let mut st: Dop853<[f64; 1]> = Dop853::new(StepperOptions::default());
    assert!(st.attempt(&g, &[0.0], &[1.0], 0.3).is_none());
    // A pole a little further on is not seen.
    let g = |y: &[f64; 1]| Some([if y[0] == 0.31 { f64::INFINITY } else { 1.0 }]);
    assert!(st.attempt(&g, &[0.0], &[1.0], 0.3).is_some());
}

#[test]
fn unrolled_stages_match_the_published_tableau() {
    use poppet::flow::tableau::{A, B, D, E3, E5};
    let valve = Valve::default();
    let f = |y: &[f64; 3]| Some(valve.rhs(y));
    let y = [0.7, -0.4, 11.5];
    let h = 0.03;
    // Straight from the tableau.
    let mut k = [[0.0; 3]; 16];
    k[0] = valve.rhs(&y);
    let stage = |k: &[[f64; 3]; 16], s: usize| {
        let mut ys = y;
        for j in 0..s {
            for i in 0..3 {
                ys[i] += h * A[s][j] * k[j][i];
            }
        }
        ys
    };
    for s in 1..12 {
        k[s] = valve.rhs(&stage(&k, s));
    }
    let mut y1 = y;
    for j in 0..12 {
        for i in 0..3 {
            y1[i] += h * B[j] * k[j][i];
        }
    }
    k[12] = valve.rhs(&y1);
    for s in 13..16 {
        k[s] = valve.rhs(&stage(&k, s));
    }
    let opts = StepperOptions::default();
    let mut st: Dop853<[f64; 3]> = Dop853::new(opts);
    let calls = std::cell::Cell::new(0u64);
    let counted = |y: &[f64; 3]| {
        calls.set(calls.get() + 1);
        f(y)
    };
    let (y1u, f1u, err) = st.attempt(&counted, &y, &k[0], h).unwrap();
    // Twelve evaluations (eleven stages and the end), each counted.
    assert_eq!((calls.get(), st.nfev), (12, 12));
    // Hairer's error norm: the 5th- and 3rd-order estimates scaled by atol + rtol max(|y|,
    // |y1|), err = h E5 / sqrt(n (E5 + 0.01 E3)) with E5, E3 their sums of squares.
    let (mut sum5, mut sum3) = (0.0, 0.0);
    for i in 0..3 {
        let sk = opts.atol + opts.rtol * y[i].abs().max(y1[i].abs());
        let e5: f64 = (0..13).map(|j| E5[j] * k[j][i]).sum();
        let e3: f64 = (0..13).map(|j| E3[j] * k[j][i]).sum();
        sum5 += (e5 / sk).powi(2);
        sum3 += (e3 / sk).powi(2);
    }
    let hairer = h * sum5 / (3.0 * (sum5 + 0.01 * sum3)).sqrt();
    assert!(
        hairer > 1e-6 && sum3 > 0.0,
        "a step with an error to measure: {hairer:e}"
    );
    assert!(
        (err - hairer).abs() <= 1e-10 * hairer,
        "error norm {err:e} vs Hairer's {hairer:e}"
    );
    let step = poppet::flow::Step {
        t0: 0.0,
        h,
        y0: y,
        f0: k[0],
        y1: y1u,
        f1: f1u,
        h_next: h,
    };
    st.dense(&counted, &step).unwrap();
    // The dense output's three extra stages.
    assert_eq!((calls.get(), st.nfev), (15, 15));
    for i in 0..3 {
        assert!((y1u[i] - y1[i]).abs() <= 1e-15 * (1.0 + y1[i].abs()));
        assert!((f1u[i] - k[12][i]).abs() <= 1e-13 * (1.0 + k[12][i].abs()));
        let e5: f64 = (0..13).map(|j| E5[j] * k[j][i]).sum();
        let e3: f64 = (0..13).map(|j| E3[j] * k[j][i]).sum();
        let (u5, u3) = poppet::flow::stages::error_components(&k, i);
        assert!((u5 - e5).abs() <= 1e-13 * (1.0 + e5.abs()));
        assert!((u3 - e3).abs() <= 1e-13 * (1.0 + e3.abs()));
        for r in 0..4 {
            let d: f64 = (0..16).map(|j| D[r][j] * k[j][i]).sum();
            let du = poppet::flow::stages::dense_coefficient(&k, r)[i];
            assert!((du - d).abs() <= 1e-12 * (1.0 + d.abs()));
        }
    }
}

/// The published tableau satisfies the order conditions of its methods: the nodes are the
/// row sums of the matrix (dense stages too), the weights integrate c^(k-1) exactly for
/// k <= 8 and not for k = 9, and the 5th- and 3rd-order error estimators (differences of two
/// solutions) annihilate c^(k-1) for k <= 5 and k <= 3 but not one order beyond; four trees
/// of orders 3 and 4 hold for the 8th-order weights. A sign flip of any one coefficient of
/// the matrix, the weights or the estimators breaks one of these.
#[test]
fn the_tableau_satisfies_the_order_conditions_of_its_methods() {
    use poppet::flow::tableau::{A, B, C, E3, E5};
    for (i, row) in A.iter().enumerate() {
        let sum: f64 = row.iter().sum();
        assert!(
            (sum - C[i]).abs() < 1e-13,
            "row {i}: sum {sum} vs c = {}",
            C[i]
        );
    }
    let moment =
        |w: &[f64], k: i32| -> f64 { w.iter().zip(C).map(|(w, c)| w * c.powi(k - 1)).sum() };
    for k in 1..=9 {
        let exact = 1.0 / k as f64;
        let b = moment(&B, k) - exact;
        if k <= 8 {
            assert!(b.abs() < 1e-14, "weights, c^{}: {b:e}", k - 1);
        } else {
            assert!(
                b.abs() > 1e-6,
                "an 8th-order rule is not exact for c^8: {b:e}"
            );
        }
    }
    for (w, order, name) in [(&E5[..], 5, "E5"), (&E3[..], 3, "E3")] {
        for k in 1..=order {
            assert!(moment(w, k).abs() < 1e-14, "{name}, c^{}", k - 1);
        }
        assert!(
            moment(w, order + 1).abs() > 1e-4,
            "{name} of order {order} only"
        );
    }
    // Trees of orders 3 and 4: sum b_i a_ij c_j = 1/6, sum b_i c_i a_ij c_j = 1/8,
    // sum b_i a_ij c_j^2 = 1/12, sum b_i a_ij a_jk c_k = 1/24.
    let ac = |i: usize, p: i32| -> f64 { (0..16).map(|j| A[i][j] * C[j].powi(p)).sum() };
    let tree = |f: &dyn Fn(usize) -> f64| -> f64 { (0..12).map(|i| B[i] * f(i)).sum() };
    let aac = |i: usize| -> f64 { (0..16).map(|j| A[i][j] * ac(j, 1)).sum() };
    for (value, exact, name) in [
        (tree(&|i| ac(i, 1)), 1.0 / 6.0, "b.A.c"),
        (tree(&|i| C[i] * ac(i, 1)), 1.0 / 8.0, "b.(c A c)"),
        (tree(&|i| ac(i, 2)), 1.0 / 12.0, "b.A.c^2"),
        (tree(&aac), 1.0 / 24.0, "b.A.A.c"),
    ] {
        assert!((value - exact).abs() < 1e-13, "{name}: {value} vs {exact}");
    }
}

/// The first step follows Hairer's heuristic for order 8, worked out by hand for the
/// oscillator at (1, 0) with rtol = atol = 1e-6: an explicit Euler probe of h0 = 0.01 d0/d1,
/// then h1 = (0.01 / max(d1, d2))^(1/8), and the smaller of 100 h0 and h1.
#[test]
fn the_first_step_is_hairers_for_order_eight() {
    let opts = StepperOptions {
        rtol: 1e-6,
        atol: 1e-6,
        ..StepperOptions::default()
    };
    let mut st: Dop853<[f64; 2]> = Dop853::new(opts);
    let y = [1.0, 0.0];
    let h = st.initial_step(&osc, &y, &osc(&y).unwrap());
    let sk = [2e-6, 1e-6];
    let rms = |a: f64, b: f64| ((a * a + b * b) / 2.0).sqrt();
    let (d0, d1) = (rms(1.0 / sk[0], 0.0), rms(0.0, 1.0 / sk[1]));
    let h0 = 0.01 * d0 / d1;
    // f at the Euler probe (1, -h0) is (-h0, -1); it differs from f(y) = (0, -1) by (-h0, 0).
    let d2 = rms(-h0 / sk[0], 0.0) / h0;
    let h1 = (0.01 / d1.max(d2)).powf(1.0 / 8.0);
    let want = (100.0 * h0).min(h1);
    assert!((h - want).abs() < 1e-12 * want, "{h} vs {want}");
    assert!((0.1..0.11).contains(&h), "{h}");
}

#[test]
fn the_first_step_is_hairers_where_the_state_is_small_against_its_rate() {
    // Two more branches of the heuristic, worked out by hand at rtol = atol = 1e-6.
    let opts = StepperOptions {
        rtol: 1e-6,
        atol: 1e-6,
        ..StepperOptions::default()
    };
    let rms = |a: f64, b: f64| ((a * a + b * b) / 2.0).sqrt();
    // A fast oscillator x'' = -10⁶ x from (1, 0): h0 = 0.01 d0 / d1 is small, and 100 h0 is
    // the step.
    let fast = |y: &[f64; 2]| Some([y[1], -1e6 * y[0]]);
    let y = [1.0, 0.0];
    let h = Dop853::new(opts).initial_step(&fast, &y, &fast(&y).unwrap());
    let sk = [2e-6, 1e-6];
    let (d0, d1) = (rms(1.0 / sk[0], 0.0), rms(0.0, 1e6 / sk[1]));
    let h0 = 0.01 * d0 / d1;
    // At the Euler probe (1, -10⁶ h0) the field differs from f(y) by (-10⁶ h0, 0).
    let d2 = rms(1e6 * h0 / sk[0], 0.0) / h0;
    let h1 = (0.01 / d1.max(d2)).powf(1.0 / 8.0);
    assert!(100.0 * h0 < h1);
    assert!((h - 100.0 * h0).abs() < 1e-12 * h, "{h} vs {}", 100.0 * h0);
    // Falling from rest at the origin: the state is zero, so h0 = 1e-6; the probe moves
    // (0, -1e-6), where the field differs by (-1e-6, 0).
    let fall = |y: &[f64; 2]| Some([y[1], -1.0]);
    let y = [0.0, 0.0];
    let h = Dop853::new(opts).initial_step(&fall, &y, &fall(&y).unwrap());
    let d1 = rms(0.0, 1.0 / 1e-6);
    let d2 = rms(1e-6 / 1e-6, 0.0) / 1e-6;
    let h1 = (0.01 / d1.max(d2)).powf(1.0 / 8.0);
    let want = (100.0 * 1e-6f64).min(h1);
    assert!((h - want).abs() < 1e-12 * want, "{h} vs {want}");
    // x'' = -4 x from (0, 1): the field's change along the probe, d2, is the larger rate.
    let osc4 = |y: &[f64; 2]| Some([y[1], -4.0 * y[0]]);
    let y = [0.0, 1.0];
    let h = Dop853::new(opts).initial_step(&osc4, &y, &osc4(&y).unwrap());
    let sk = [1e-6, 2e-6];
    let (d0, d1) = (rms(0.0, 1.0 / sk[1]), rms(1.0 / sk[0], 0.0));
    let h0 = 0.01 * d0 / d1;
    // At the probe (h0, 1) the field is (1, -4 h0): it differs by (0, -4 h0).
    let d2 = rms(0.0, 4.0 * h0 / sk[1]) / h0;
    assert!(d2 > d1);
    let want = (100.0 * h0).min((0.01 / d2).powf(1.0 / 8.0));
    assert!((h - want).abs() < 1e-12 * want, "{h} vs {want}");
    // At an equilibrium away from the origin (x'' = 1 - x at x = 1) the rates vanish: h0 =
    // 1e-6, the probe does not move, and the step is max(1e-3 h0, 1e-6) = 1e-6.
    let shifted = |y: &[f64; 2]| Some([y[1], 1.0 - y[0]]);
    let y = [1.0, 0.0];
    let mut st = Dop853::new(opts);
    let h = st.initial_step(&shifted, &y, &shifted(&y).unwrap());
    assert_eq!(h, 1e-6);
    // The heuristic costs one evaluation, at the probe.
    assert_eq!(st.nfev, 1);
    // A probe outside the field's domain (here y2 < 0, with x'' = -x from (1, 0), h0 = 0.005
    // as in the first case) gives 1e-3 h0, or ten times min_step if that is larger.
    let guarded = |y: &[f64; 2]| (y[1] >= 0.0).then_some([y[1], -y[0]]);
    let y = [1.0, 0.0];
    let h0 = 0.01 * rms(1.0 / 2e-6, 0.0) / rms(0.0, 1.0 / 1e-6);
    let h = Dop853::new(opts).initial_step(&guarded, &y, &[0.0, -1.0]);
    assert!((h - 1e-3 * h0).abs() < 1e-12 * h, "{h} vs {}", 1e-3 * h0);
    let coarse = StepperOptions {
        min_step: 1e-3,
        ..opts
    };
    let h = Dop853::new(coarse).initial_step(&guarded, &y, &[0.0, -1.0]);
    assert!((h - 1e-2).abs() < 1e-15, "{h}");
}

#[test]
fn stepper_options_refuse_every_setting_outside_their_ranges() {
    let ok = StepperOptions {
        max_step: 0.5,
        ..StepperOptions::default()
    };
    assert!(ok.validate().is_ok());
    assert!(
        StepperOptions::default().validate().is_ok(),
        "an infinite max_step is allowed"
    );
    let with = |f: &dyn Fn(&mut StepperOptions)| {
        let mut o = ok;
        f(&mut o);
        o.validate()
    };
    for v in [0.0, -1e-10, 1.0, 2.0, f64::NAN] {
        assert!(with(&|o| o.rtol = v).is_err(), "rtol {v}");
        assert!(with(&|o| o.atol = v).is_err(), "atol {v}");
    }
    // A bad max_step is named as such (min_step < max_step alone would refuse it too, but
    // blame min_step).
    for v in [0.0, -1.0, f64::NAN] {
        match with(&|o| o.max_step = v) {
            Err(poppet::Error::InvalidSetting { name, .. }) => assert_eq!(name, "max_step"),
            r => panic!("max_step {v}: {r:?}"),
        }
    }
    // min_step: finite, positive and below max_step (0.5 here).
    for v in [0.0, -1e-15, f64::NAN, f64::INFINITY, 0.5, 1.0] {
        assert!(with(&|o| o.min_step = v).is_err(), "min_step {v}");
    }
    assert!(with(&|o| o.min_step = 0.4999).is_ok());
}

/// A DOP853 step asked for below `min_step` fails at once (no trial step is spent), one of
/// exactly `min_step` is taken, and a last step cut short by `t_max` is taken however short.
#[test]
fn a_dop853_step_shorter_than_min_step_fails_unless_it_is_the_last() {
    let opts = StepperOptions {
        min_step: 1e-3,
        ..StepperOptions::default()
    };
    let y = [1.0, 0.0];
    let fy = osc(&y).unwrap();
    let mut st: Dop853<[f64; 2]> = Dop853::new(opts);
    match st.advance(&osc, 0.0, &y, &fy, 5e-4, 10.0) {
        Err(poppet::Error::StepSizeUnderflow { t, h }) => assert_eq!((t, h), (0.0, 5e-4)),
        other => panic!("a step of 5e-4 below min_step 1e-3: {other:?}"),
    }
    assert_eq!(st.nfev, 0, "no trial step before the underflow");
    let step = st.advance(&osc, 0.0, &y, &fy, 1e-3, 10.0).unwrap();
    assert_eq!(step.h, 1e-3, "a step of exactly min_step");
    for t_max in [1e-6, 4e-4, 0.999e-3] {
        let step = st.advance(&osc, 0.0, &y, &fy, 1.0, t_max).unwrap();
        assert_eq!(step.h, t_max, "the last step, to {t_max:e}");
        assert!((step.y1[0] - t_max.cos()).abs() < 1e-15);
        assert!((step.y1[1] + t_max.sin()).abs() < 1e-15);
    }
}

/// The stepper's counters of rejected steps, against the evaluations of the field: a step
/// rejected for its error spends all twelve evaluations of a trial step, one rejected for a
/// stage outside the domain ends at its one evaluation there.
#[test]
fn rejected_steps_are_counted_as_the_field_sees_them() {
    // Rejected for the error only: the oscillator from a first try of 1.0 at 1e-10.
    let calls = std::cell::Cell::new(0u64);
    let counted = |y: &[f64; 2]| {
        calls.set(calls.get() + 1);
        osc(y)
    };
    let y = [1.0, 0.0];
    let mut st: Dop853<[f64; 2]> = Dop853::new(StepperOptions::default());
    let step = st
        .advance(&counted, 0.0, &y, &osc(&y).unwrap(), 1.0, 10.0)
        .unwrap();
    assert!(step.h < 0.5, "the first try is too long: {}", step.h);
    assert_eq!(calls.get() % 12, 0);
    assert!(calls.get() >= 24);
    assert_eq!((st.accepted, st.rejected), (1, calls.get() / 12 - 1));
    // Rejected for the domain only: y' = 1 in y < 1 has no error, so a trial step fails
    // only where a stage leaves the domain.
    let (inside, outside) = (std::cell::Cell::new(0u64), std::cell::Cell::new(0u64));
    let bounded = |y: &[f64; 1]| {
        if y[0] < 1.0 {
            inside.set(inside.get() + 1);
            Some([1.0])
        } else {
            outside.set(outside.get() + 1);
            None
        }
    };
    for h_try in [1.5, 8.0, 100.0] {
        let mut st: Dop853<[f64; 1]> = Dop853::new(StepperOptions::default());
        outside.set(0);
        let step = st
            .advance(&bounded, 0.0, &[0.0], &[1.0], h_try, 1e3)
            .unwrap();
        assert!(step.h < 1.0 && (step.y1[0] - step.h).abs() < 1e-15);
        assert!(outside.get() >= 1, "h_try {h_try}");
        assert_eq!(
            (st.accepted, st.rejected),
            (1, outside.get()),
            "h_try {h_try}"
        );
    }
}

/// `integrate` refuses times that are not finite or not increasing (each of the three
/// conditions alone), counts every evaluation of the field (the start's included), and ends
/// on `t1` with its last step: a run from `t0` takes the steps of the same run from 0 (the
/// field is autonomous).
#[test]
fn integrate_checks_its_times_counts_its_evaluations_and_ends_on_t1() {
    let opts = StepperOptions::default();
    let unit = |_: &[f64; 1]| Some([1.0]);
    // The cases that would run on, with a condition dropped, come last.
    for (t0, t1) in [
        (1.0, 1.0),
        (1.0, 0.5),
        (0.0, f64::NAN),
        (f64::NAN, 1.0),
        (0.0, f64::INFINITY),
        (f64::NEG_INFINITY, 1.0),
    ] {
        assert!(
            integrate(&unit, t0, [0.0], t1, opts).is_err(),
            "t0 = {t0}, t1 = {t1}"
        );
    }
    let calls = std::cell::Cell::new(0u64);
    let counted = |y: &[f64; 2]| {
        calls.set(calls.get() + 1);
        osc(y)
    };
    let (y, st) = integrate(&counted, 0.0, [1.0, 0.0], 3.0, opts).unwrap();
    assert_eq!(st.nfev, calls.get());
    assert!((y[0] - 3f64.cos()).abs() < 1e-9);
    // Spans from t0 in (0, 1) to t1 in (2, 3).
    for i in 0..300 {
        let t0 = (0.618_034 * i as f64).fract();
        let t1 = 2.0 + (0.414_214 * i as f64 + 0.3).fract();
        let (y, st) = integrate(&unit, t0, [0.0], t1, opts).unwrap();
        let (y_ref, st_ref) = integrate(&unit, 0.0, [0.0], t1 - t0, opts).unwrap();
        assert_eq!(st.accepted, st_ref.accepted, "[{t0}, {t1}]");
        // Seven steps of twelve stages each, against the exact y = t1 - t0.
        for y in [y[0], y_ref[0]] {
            assert!(
                (y - (t1 - t0)).abs() <= 16.0 * f64::EPSILON * t1,
                "[{t0}, {t1}]: {y}"
            );
        }
    }
}
