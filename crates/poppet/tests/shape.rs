#![allow(clippy::needless_range_loop)]
//! The valve with a lift-dependent area and discharge coefficient: its derivatives and
//! Taylor series against independent computations, the paper's model recovered bit for bit
//! with zero coefficients, and the physical file's coefficients scaled both ways.

use poppet::flow::{integrate, StepperOptions};
use poppet::model::{ImpactingSystem, VectorField};
use poppet::sim::{Recorder, SimOptions, Simulator};
use poppet::valve::units::{LiftDependence, PhysicalValve};
use poppet::valve::{LiftShape, Valve, ValveParams};

fn shaped(q: f64, delta: f64, area: [f64; 2], discharge: [f64; 2]) -> Valve {
    Valve::new(ValveParams {
        q,
        delta,
        shape: Some(LiftShape { area, discharge }),
        ..ValveParams::default()
    })
    .unwrap()
}

const SHAPES: [([f64; 2], [f64; 2]); 4] = [
    ([0.1, 0.0], [0.0, 0.0]),
    ([0.3, -0.02], [-0.1, 0.01]),
    ([0.0, 0.05], [0.2, 0.0]),
    ([-0.05, 0.0], [0.0, -0.01]),
];

#[test]
fn derivatives_agree_with_differences_of_the_field() {
    for (area, discharge) in SHAPES {
        let v = shaped(3.0, 10.0, area, discharge);
        for y in [[0.5, 0.3, 9.0], [2.0, -1.0, 12.0], [0.05, 0.0, 10.5]] {
            let j = v.jacobian(&y);
            let h = 1e-6;
            for c in 0..3 {
                let (mut yp, mut ym) = (y, y);
                yp[c] += h;
                ym[c] -= h;
                let (fp, fm) = (v.rhs(&yp), v.rhs(&ym));
                for r in 0..3 {
                    let fd = (fp[r] - fm[r]) / (2.0 * h);
                    assert!(
                        (fd - j[r][c]).abs() <= 1e-7 * (1.0 + fd.abs()),
                        "J[{r}][{c}]"
                    );
                }
            }
            let (u, w, z) = ([0.3, -0.2, 0.7], [1.0, 0.4, -0.5], [-0.6, 0.1, 0.9]);
            let second = v.second(&y, &u, &w);
            let third = v.third(&y, &u, &w, &z);
            let jv = |y: &[f64; 3]| {
                let j = v.jacobian(y);
                [0, 1, 2].map(|r| (0..3).map(|c| j[r][c] * u[c]).sum::<f64>())
            };
            let (mut yp, mut ym) = (y, y);
            for i in 0..3 {
                yp[i] += h * w[i];
                ym[i] -= h * w[i];
            }
            let (a, b) = (jv(&yp), jv(&ym));
            for r in 0..3 {
                let fd = (a[r] - b[r]) / (2.0 * h);
                assert!((fd - second[r]).abs() <= 1e-6 * (1.0 + fd.abs()), "D2[{r}]");
            }
            let (mut yp, mut ym) = (y, y);
            for i in 0..3 {
                yp[i] += h * z[i];
                ym[i] -= h * z[i];
            }
            let (a, b) = (v.second(&yp, &u, &w), v.second(&ym, &u, &w));
            for r in 0..3 {
                let fd = (a[r] - b[r]) / (2.0 * h);
                assert!((fd - third[r]).abs() <= 1e-6 * (1.0 + fd.abs()), "D3[{r}]");
            }
        }
    }
}

#[test]
fn the_taylor_series_agrees_with_the_integrator() {
    let opts = StepperOptions {
        rtol: 1e-14,
        atol: 1e-15,
        ..StepperOptions::default()
    };
    for (area, discharge) in SHAPES {
        let v = shaped(0.5, 20.0, area, discharge);
        for y0 in [[0.0, 0.2, 17.5], [0.0, 0.01, 19.8], [0.3, -0.4, 12.0]] {
            let mut c = [[0.0; 3]; 27];
            assert!(v.taylor(&y0, &mut c));
            for t in [0.01, 0.05, 0.1] {
                let (exact, _) =
                    integrate(&|y: &[f64; 3]| Some(v.rhs(y)), 0.0, y0, t, opts).unwrap();
                let mut tk = 1.0;
                let mut sum = [0.0; 3];
                for ck in &c {
                    for i in 0..3 {
                        sum[i] += ck[i] * tk;
                    }
                    tk *= t;
                }
                for i in 0..3 {
                    assert!(
                        (sum[i] - exact[i]).abs() < 1e-13 * (1.0 + exact[i].abs()),
                        "shape {area:?} {discharge:?}, y0 {y0:?}, t {t}, component {i}"
                    );
                }
            }
        }
    }
}

#[test]
fn zero_coefficients_are_the_papers_model_bit_for_bit() {
    for q in [0.1, 0.8, 2.0, 5.0, 9.0] {
        for delta in [5.0, 10.0, 20.0] {
            let plain = Valve::new(ValveParams {
                q,
                delta,
                ..ValveParams::default()
            })
            .unwrap();
            let zero = shaped(q, delta, [0.0, 0.0], [0.0, 0.0]);
            let run = |v: &Valve| {
                let mut rec = Recorder::default();
                let s = Simulator::new(v, SimOptions::default())
                    .unwrap()
                    .run(0.0, v.default_start(), 100.0, &mut rec)
                    .unwrap();
                (rec.events, s.y_end)
            };
            assert!(run(&plain) == run(&zero), "q {q}, δ {delta}");
            assert_eq!(plain.equilibrium_lift(), zero.equilibrium_lift());
        }
    }
}

#[test]
fn the_equilibrium_with_a_shape_zeroes_the_field() {
    for (area, discharge) in SHAPES {
        for i in 0..50 {
            let q = 0.2 + 0.1 * i as f64;
            let v = shaped(q, 10.0, area, discharge);
            let y = v.equilibrium_guess().expect("an equilibrium");
            let f = v.rhs(&y);
            assert!(
                f.iter().all(|c| c.abs() <= 1e-10 * (1.0 + q)),
                "q {q}, shape {area:?} {discharge:?}: {f:?}"
            );
            assert!(y[0] > 0.0);
        }
    }
}

#[test]
fn the_physical_coefficients_scale_with_the_lift_unit_both_ways() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/hand-valve.toml"
    ))
    .unwrap();
    let mut v: PhysicalValve = toml::from_str(&text).unwrap();
    // The hand valve's lift scale is 1 mm: coefficients per mm are the dimensionless ones,
    // per cm they are ten (a hundred) times smaller.
    v.seat.lift_dependence = Some(LiftDependence {
        lift_unit: "cm".into(),
        area: [2.0, 30.0],
        discharge: [-1.0, 5.0],
    });
    let (p, sc) = v.dimensionless().unwrap();
    assert!((sc.lift.value() - 1e-3).abs() < 1e-15);
    let sh = p.shape.unwrap();
    for (a, b) in sh.area.iter().zip([0.2, 0.3]) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    for (a, b) in sh.discharge.iter().zip([-0.1, 0.05]) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    let back = v.with_dimensionless(&p).unwrap();
    let l = back.seat.lift_dependence.unwrap();
    assert_eq!(l.lift_unit, "cm");
    for (a, b) in l.area.iter().zip([2.0, 30.0]) {
        assert!((a - b).abs() < 1e-10, "{a} vs {b}");
    }
}

/// With an upper stop, a shape is refused exactly when its area or discharge coefficient
/// reaches zero or below somewhere on the lift range up to the stop (the lowest of 20 001
/// evenly spaced lifts, over a grid of coefficients and stops; shapes whose lowest value lies
/// within 1e-6 of zero are left out, where the sampling could miss the vertex).
#[test]
fn a_shape_that_turns_non_positive_below_the_stop_is_refused() {
    let (mut refused, mut accepted) = (0, 0);
    for top in [0.05, 0.5, 1.0, 3.0] {
        for i in 0..21 {
            for j in 0..21 {
                let c1 = -6.0 + 12.0 * i as f64 / 20.0;
                let c2 = -6.0 + 12.0 * j as f64 / 20.0;
                let sampled = (0..=20_000)
                    .map(|k| {
                        let x = top * k as f64 / 20_000.0;
                        1.0 + c1 * x + c2 * x * x
                    })
                    .fold(f64::INFINITY, f64::min);
                if sampled.abs() < 1e-6 {
                    continue;
                }
                for (area, discharge) in [([c1, c2], [0.0, 0.0]), ([0.0, 0.0], [c1, c2])] {
                    let p = ValveParams {
                        q: 1.0,
                        delta: 10.0,
                        lift_max: Some(top),
                        shape: Some(LiftShape { area, discharge }),
                        ..ValveParams::default()
                    };
                    let got = Valve::new(p);
                    assert_eq!(
                        got.is_err(),
                        sampled <= 0.0,
                        "top {top}, coefficients {c1}, {c2}: lowest {sampled}"
                    );
                    if got.is_err() {
                        refused += 1;
                    } else {
                        accepted += 1;
                    }
                }
            }
        }
    }
    assert!(
        refused >= 200 && accepted >= 200,
        "{refused} refused, {accepted} accepted"
    );
}
