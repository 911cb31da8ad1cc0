//! The designer's check against the computations it is built on, in dimensionless form: the
//! Hopf point of the equilibrium, carried sweeps up and down, the equilibrium's closed-form
//! pressure (overpressure, blowdown), the border of the pinned state in closed form, grazing
//! between impacting and smooth oscillation, and every bad request refused before work.

use poppet::equilibria::hopf::hopf_points;
use poppet::model::{Parameters, VectorField};
use poppet::sim::SimOptions;
use poppet::study::Quiet;
use poppet::sweep::{attractor, sweep, Axis, Direction, WindowSettings};
use poppet::valve::studies::check::{Check, Regime};
use poppet::valve::studies::{CheckStudy, HopfScan};
use poppet::valve::units::PhysicalValve;
use poppet::valve::{LiftShape, Valve, ValveParams};

fn hand_valve() -> PhysicalValve {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/hand-valve.toml"
    ))
    .unwrap();
    toml::from_str(&text).unwrap()
}

/// The hand valve with dimensionless changes (its scales: 1 mm, 0.4 bar, 12 l/min per unit q).
fn hand_with(f: impl Fn(&mut ValveParams)) -> PhysicalValve {
    let v = hand_valve();
    let (mut p, _) = v.dimensionless().unwrap();
    f(&mut p);
    v.with_dimensionless(&p).unwrap()
}

fn valve_of(v: &PhysicalValve) -> Valve {
    Valve::new(v.dimensionless().unwrap().0).unwrap()
}

fn run(v: &PhysicalValve, study: &CheckStudy) -> Check {
    study.compute(v, &Quiet).unwrap()
}

#[test]
fn margins_and_regimes_are_the_librarys_hopf_point_and_sweeps() {
    // Flows 0 to 120 l/min (q 0 to 10) in steps of 6 l/min; the rated 108 l/min on the grid.
    let v = hand_valve();
    let study = CheckStudy {
        rated_flow_lpm: Some(108.0),
        flow_range_lpm: Some((0.0, 120.0)),
        points: 21,
        ..CheckStudy::default()
    };
    let c = run(&v, &study);
    let valve = valve_of(&v);
    let scale = 12.0; // l/min per unit q
                      // The Hopf point: the equilibrium branch's, at the valve's δ.
    let h = HopfScan {
        q_min: 1e-3,
        q_max: 10.0,
    }
    .compute(&valve)
    .unwrap();
    let mine = c.hopf.expect("a Hopf point in the range");
    assert!((mine.q - h[0].param("q")).abs() <= 1e-9);
    assert!((mine.flow_lpm - scale * mine.q).abs() <= 1e-9 * mine.flow_lpm);
    assert_eq!(mine.kind, h[0].kind);
    let direct = hopf_points(
        &valve.with_param("q", 1e-3).unwrap(),
        "q",
        10.0,
        None,
        &Default::default(),
    )
    .unwrap()
    .0;
    assert!((direct[0].param("q") - mine.q).abs() <= 1e-9);
    // The regimes: the library's carried sweeps over the same flows.
    let axis = Axis::new("q", 0.0, 10.0, 21).unwrap();
    let opts = SimOptions::at_tolerance(study.tol);
    for dir in [Direction::Up, Direction::Down] {
        let mut theirs = Vec::new();
        sweep(
            &valve,
            &axis,
            dir,
            valve.default_start(),
            &opts,
            &study.window,
            &mut |p| theirs.push((p.value, Regime::of(&p.attractor))),
        )
        .unwrap();
        theirs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mine: Vec<(f64, Regime)> = c
            .points
            .iter()
            .filter(|p| p.direction == dir)
            .map(|p| (p.q, p.regime))
            .collect();
        assert_eq!(mine.len(), theirs.len());
        for (m, t) in mine.iter().zip(&theirs) {
            assert!((m.0 - t.0).abs() <= 1e-12 * (1.0 + t.0));
            assert_eq!(m.1, t.1, "{dir:?} at q = {}", t.0);
        }
    }
    // Above the Hopf point the valve is open at its equilibrium: the overpressure is the
    // closed form 100 y1 / δ, y1 the root of y1 √(y1 + δ) = q.
    let at = c
        .points
        .iter()
        .find(|p| (p.flow_lpm - 108.0).abs() < 1e-9 && p.direction == Direction::Up)
        .unwrap();
    let rated = valve.with_param("q", at.q).unwrap();
    assert_eq!(at.regime, Regime::StableOpen);
    let exact = 100.0 * rated.equilibrium_lift() / rated.p.delta;
    let o = c.overpressure_percent.unwrap();
    assert!(
        (o - exact).abs() <= 1e-6 * exact,
        "overpressure {o} vs {exact}"
    );
    let v_rated = c
        .verdicts
        .iter()
        .find(|v| v.name == "overpressure")
        .unwrap();
    assert_eq!(v_rated.pass, Some(o <= 10.0));
    let stable = c
        .verdicts
        .iter()
        .find(|v| v.name == "stable-at-rated-flow")
        .unwrap();
    assert_eq!(stable.pass, Some(true));
    // no-chatter counts the vibrating flows above zero.
    let n = c
        .points
        .iter()
        .filter(|p| p.q > 0.0 && p.regime.vibrates())
        .count();
    let nc = c.verdicts.iter().find(|v| v.name == "no-chatter").unwrap();
    assert_eq!(nc.value, Some(n as f64));
    assert_eq!(nc.pass, Some(n == 0));
    // Set pressure: δ P = 10 × 0.4 bar.
    assert!((c.set_pressure_bar - 4.0).abs() < 1e-12);
    assert!(c.blowdown_percent.is_none(), "constant area: no blowdown");
}

#[test]
fn grazing_of_the_hopf_cycle_separates_impacting_from_smooth_oscillation() {
    let v = hand_valve();
    let c = run(
        &v,
        &CheckStudy {
            rated_flow_lpm: Some(96.0),
            flow_range_lpm: Some((0.0, 120.0)),
            points: 6,
            ..CheckStudy::default()
        },
    );
    let g = c.grazing.expect("the Hopf cycle grazes in the range").q;
    let h = c.hopf.unwrap().q;
    assert!(g < h, "grazing {g} below the Hopf point {h}");
    let valve = valve_of(&v);
    let opts = SimOptions::at_tolerance(1e-10);
    let w = WindowSettings::default();
    // Just above grazing the Hopf cycle (stable, supercritical here) misses the seat; just
    // below, the motion impacts.
    for (dq, want) in [(0.05, Regime::Oscillating), (-0.05, Regime::Impacting)] {
        let m = valve.with_param("q", g + dq).unwrap();
        let a = attractor(&m, m.default_start(), &opts, &w).unwrap();
        assert_eq!(Regime::of(&a), want, "q = grazing {g} + {dq}");
    }
}

#[test]
fn pinned_flows_begin_at_the_closed_form_border_and_hold_the_closed_form_pressure() {
    // A stop at 0.5 mm (y_max = 0.5): pinned possible from q_b = y_max √(y_max + δ).
    for delta in [5.0, 10.0] {
        let v = hand_with(|p| {
            p.lift_max = Some(0.5);
            p.delta = delta;
        });
        let c = run(
            &v,
            &CheckStudy {
                rated_flow_lpm: Some(60.0),
                flow_range_lpm: Some((0.0, 72.0)),
                points: 200,
                ..CheckStudy::default()
            },
        );
        let qb = 0.5 * (0.5f64 + delta).sqrt();
        let border = c.pinned_from.expect("a border in the range");
        assert!((border.q - qb).abs() <= 1e-10 * qb, "{} vs {qb}", border.q);
        let pinned: Vec<_> = c
            .points
            .iter()
            .filter(|p| p.regime == Regime::Pinned)
            .collect();
        assert!(pinned.len() > 100, "{} pinned flows", pinned.len());
        for p in &pinned {
            assert!(p.q >= qb, "pinned at q = {} below the border {qb}", p.q);
            let exact = (p.q / 0.5) * (p.q / 0.5) * 0.4;
            assert!(
                (p.mean_pressure_bar - exact).abs() <= 1e-6 * exact,
                "q {}: {} bar vs {exact}",
                p.q,
                p.mean_pressure_bar
            );
            assert!(
                (p.max_lift_mm - 0.5).abs() < 1e-12,
                "lift {}",
                p.max_lift_mm
            );
        }
        // Well above the border the valve is pinned both ways.
        for p in c.points.iter().filter(|p| p.q > 1.2 * qb) {
            assert_eq!(p.regime, Regime::Pinned, "q {} ({:?})", p.q, p.direction);
        }
        assert!((c.max_lift_mm.unwrap() - 0.5).abs() < 1e-12);
    }
}

#[test]
fn blowdown_is_the_reseat_pressure_of_the_falling_sweep() {
    // Heavily damped, with an area growing with the lift: the open equilibrium sits at
    // y3 = (y1 + δ) / A(y1), below δ when a1 δ > 1. Falling in flow the valve stays open at
    // its equilibrium down to some flow, then touches the seat: the blowdown is the closed
    // form at the lowest flow of that open run.
    for a1 in [0.05, 0.2, 0.5, 1.0] {
        let v = hand_with(|p| {
            p.kappa = 50.0;
            p.shape = Some(LiftShape {
                area: [a1, 0.0],
                discharge: [0.0, 0.0],
            });
        });
        let c = run(
            &v,
            &CheckStudy {
                rated_flow_lpm: Some(24.0),
                flow_range_lpm: Some((0.0, 28.8)),
                points: 25,
                ..CheckStudy::default()
            },
        );
        let down: Vec<_> = c
            .points
            .iter()
            .filter(|p| p.direction == Direction::Down)
            .collect();
        assert_eq!(down[0].regime, Regime::Closed, "q = 0 is shut");
        let first = down
            .iter()
            .rposition(|p| p.regime != Regime::StableOpen)
            .expect("the valve touches its seat at low flow");
        let reseat = down[first + 1];
        assert!(
            reseat.q > 0.0 && reseat.q < 1.0,
            "reseats at q = {}",
            reseat.q
        );
        let m = valve_of(&v).with_param("q", reseat.q).unwrap();
        let y = m.equilibrium_guess().unwrap();
        let exact = 100.0 * (m.p.delta - y[2]) / m.p.delta;
        let b = c.blowdown_percent.expect("a blowdown");
        assert!(
            (b - exact).abs() <= 1e-6 * exact.abs(),
            "a1 {a1}: {b} vs {exact}"
        );
        assert_eq!(a1 * 10.0 > 1.0, b > 0.0, "a1 {a1}: blowdown {b}");
        let verdict = c.verdicts.iter().find(|v| v.name == "blowdown").unwrap();
        assert_eq!(verdict.pass, Some((2.0..=20.0).contains(&b)));
    }
}

#[test]
fn the_lift_limit_reruns_the_check_with_a_stop_at_that_fraction() {
    let v = hand_valve();
    let c = run(
        &v,
        &CheckStudy {
            points: 8,
            lift_limit: Some(0.5),
            ..CheckStudy::default()
        },
    );
    let w = c.what_if.as_ref().expect("the lift-limited check");
    // Full lift: the equilibrium lift at the top of the range (28.8 l/min, q = 2.4), 1 mm/unit.
    let top = valve_of(&v)
        .with_param("q", 2.4)
        .unwrap()
        .equilibrium_lift();
    assert!((w.max_lift_mm.unwrap() - 0.5 * top).abs() <= 1e-9);
    assert!(c.max_lift_mm.is_none());
    assert!(w.what_if.is_none());
    assert_eq!(w.points.len(), c.points.len());
}

#[test]
fn bad_requests_are_refused_before_any_work() {
    let v = hand_valve();
    let base = CheckStudy::default();
    for (why, s) in [
        (
            "one point",
            CheckStudy {
                points: 1,
                ..base.clone()
            },
        ),
        (
            "too many points",
            CheckStudy {
                points: 100_000,
                ..base.clone()
            },
        ),
        (
            "lift limit 0",
            CheckStudy {
                lift_limit: Some(0.0),
                ..base.clone()
            },
        ),
        (
            "lift limit 1.5",
            CheckStudy {
                lift_limit: Some(1.5),
                ..base.clone()
            },
        ),
        (
            "lift limit NaN",
            CheckStudy {
                lift_limit: Some(f64::NAN),
                ..base.clone()
            },
        ),
        (
            "rated outside",
            CheckStudy {
                rated_flow_lpm: Some(100.0),
                flow_range_lpm: Some((0.0, 50.0)),
                ..base.clone()
            },
        ),
        (
            "negative rated",
            CheckStudy {
                rated_flow_lpm: Some(-1.0),
                ..base.clone()
            },
        ),
        (
            "reversed range",
            CheckStudy {
                flow_range_lpm: Some((30.0, 10.0)),
                ..base.clone()
            },
        ),
        (
            "negative range",
            CheckStudy {
                flow_range_lpm: Some((-5.0, 30.0)),
                ..base.clone()
            },
        ),
        (
            "infinite range",
            CheckStudy {
                flow_range_lpm: Some((0.0, f64::INFINITY)),
                ..base.clone()
            },
        ),
        (
            "huge flow",
            CheckStudy {
                rated_flow_lpm: Some(1e12),
                flow_range_lpm: Some((0.0, 2e12)),
                ..base.clone()
            },
        ),
        (
            "bad tolerance",
            CheckStudy {
                tol: 0.1,
                ..base.clone()
            },
        ),
    ] {
        let clock = std::time::Instant::now();
        assert!(s.validate(&v).is_err(), "{why} accepted");
        assert!(s.compute(&v, &Quiet).is_err(), "{why} computed");
        assert!(
            clock.elapsed().as_secs_f64() < 0.5,
            "{why} ran before failing"
        );
    }
    let mut thresholds = base.clone();
    thresholds.thresholds.blowdown_percent = [20.0, 2.0];
    assert!(thresholds.validate(&v).is_err());
}

#[test]
fn the_charts_pinned_border_is_the_closed_form_and_the_map_agrees() {
    use poppet::study::Quiet as Q;
    use poppet::sweep::Grid;
    use poppet::valve::studies::chart::pinned_border;
    use poppet::valve::studies::MapStudy;
    for top in [0.5f64, 1.0, 2.0] {
        let base = Valve::new(ValveParams {
            lift_max: Some(top),
            ..ValveParams::default()
        })
        .unwrap();
        let border = pinned_border(&base, (0.05, 12.0), (1.0, 20.0), 64).unwrap();
        assert!(border.len() >= 32, "top {top}: {} points", border.len());
        for (q, d) in &border {
            let exact = top * (top + d).sqrt();
            assert!(
                (q - exact).abs() <= 1e-10 * exact,
                "top {top}, δ {d}: {q} vs {exact}"
            );
        }
        // The brute-force map (20 × 20) on both sides of the border: every cell clearly right
        // of it is pinned, none clearly left of it is.
        let map = MapStudy {
            poppet_version: env!("CARGO_PKG_VERSION").into(),
            fixed: [("kappa", 1.25), ("beta", 20.0), ("r", 0.8)]
                .into_iter()
                .map(|(n, v)| (n.to_string(), v))
                .chain(
                    poppet::valve::studies::map::extras(&base.p)
                        .into_iter()
                        .map(|(n, v)| (n.to_string(), v)),
                )
                .collect(),
            grid: Grid::new(
                Axis::new("q", 0.2, 12.0, 20).unwrap(),
                Axis::new("delta", 1.0, 20.0, 20).unwrap(),
            )
            .unwrap(),
            window: WindowSettings {
                transient: 100.0,
                window: 50.0,
                ..WindowSettings::default()
            },
            tol: 1e-8,
            probe: false,
        };
        let cells = map.compute(&Q).unwrap();
        let mut right = 0;
        for (i, c) in cells.iter().enumerate() {
            let c = c.as_ref().expect("every cell computed");
            let (q, d) = map.grid.point(i);
            let qb = top * (top + d).sqrt();
            if q > 1.05 * qb {
                right += 1;
                assert_eq!(c.class(), "pinned", "top {top}: q {q}, δ {d} (border {qb})");
            } else if q < 0.95 * qb {
                assert_ne!(c.class(), "pinned", "top {top}: q {q}, δ {d} (border {qb})");
            }
        }
        assert!(right > 20, "top {top}: {right} cells right of the border");
    }
}
