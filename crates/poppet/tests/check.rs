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

/// The highest pressure at any flow above zero, settled or transient, % above set pressure
/// (computed here from the points, apart from the check's own verdict).
fn highest_overpressure(c: &Check) -> f64 {
    let high = c
        .points
        .iter()
        .filter(|p| p.q > 0.0)
        .map(|p| p.peak_pressure_bar.max(p.transient_peak_pressure_bar))
        .fold(f64::NEG_INFINITY, f64::max);
    100.0 * (high - c.set_pressure_bar) / c.set_pressure_bar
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
    let o = c.overpressure_mean_percent.unwrap();
    assert!(
        (o - exact).abs() <= 1e-6 * exact,
        "overpressure {o} vs {exact}"
    );
    // At rest the peak is the mean.
    assert_eq!(c.overpressure_peak_percent, Some(o));
    // The verdict judges the highest pressure at any flow, settled or transient.
    let worst = highest_overpressure(&c);
    let v_over = c
        .verdicts
        .iter()
        .find(|v| v.name == "overpressure")
        .unwrap();
    assert!((v_over.value.unwrap() - worst).abs() <= 1e-12 * worst.abs());
    assert_eq!(v_over.pass, Some(worst <= 10.0));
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

fn example(name: &str) -> PhysicalValve {
    let path = format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

const EXAMPLES: [&str; 6] = [
    "hand-valve.toml",
    "hand-valve-lift.toml",
    "oil-valve.toml",
    "oil-valve-lift.toml",
    "water-valve.toml",
    "water-valve-lift.toml",
];

/// For every example valve: the overall verdict is the conjunction of its table (failing if
/// any verdict that applies fails, passing only if all pass), the overpressure verdict judges
/// the highest pressure at any flow checked, and the first flow of each sweep (run from the
/// valve's default start) has the peak and mean pressure of an independent simulation over
/// the same transient and window (every step point's pressure, the mean by the trapezoidal
/// rule).
#[test]
fn verdicts_of_every_example_valve_add_up_and_its_pressures_are_a_simulations() {
    use poppet::sim::{Recorder, Sampling, Simulator};
    for name in EXAMPLES {
        let v = example(name);
        let study = CheckStudy {
            points: 12,
            ..CheckStudy::default()
        };
        let c = run(&v, &study);
        assert!(c.failures.is_empty(), "{name}: {:?}", c.failures);
        let applying: Vec<_> = c.verdicts.iter().filter(|v| v.applies).collect();
        let want = if applying.iter().any(|v| v.pass == Some(false)) {
            Some(false)
        } else if applying.iter().all(|v| v.pass == Some(true)) {
            Some(true)
        } else {
            None
        };
        assert_eq!(c.overall.pass, want, "{name}");
        assert_eq!(c.definitions.len(), 8);

        let over = c
            .verdicts
            .iter()
            .find(|v| v.name == "overpressure")
            .unwrap();
        let worst_percent = highest_overpressure(&c);
        assert!((over.value.unwrap() - worst_percent).abs() <= 1e-9 * worst_percent.abs());
        assert_eq!(over.pass, Some(worst_percent <= 10.0), "{name}");
        assert_eq!(
            over.first_failure_lpm.is_some(),
            over.pass == Some(false),
            "{name}"
        );
        // The first flow above zero of each sweep, independently.
        let valve = valve_of(&v);
        let (_, scales) = v.dimensionless().unwrap();
        let bar = |y3: f64| scales.pressure_of(y3).value() * 1e-5;
        for dir in [Direction::Up, Direction::Down] {
            let sweep: Vec<_> = c
                .points
                .iter()
                .filter(|p| p.direction == dir && p.q > 0.0)
                .collect();
            let p = if dir == Direction::Up {
                sweep[0]
            } else {
                sweep[sweep.len() - 1]
            };
            if p.regime == Regime::StableOpen {
                continue; // its mean is the equilibrium's (tested above in closed form)
            }
            let m = valve.with_param("q", p.q).unwrap();
            let mut o = SimOptions::at_tolerance(study.tol);
            o.settle_tol = Some(1e-9);
            o.sampling = Sampling::None;
            o.maxima = false;
            let pre = Simulator::new(&m, o)
                .unwrap()
                .run(
                    0.0,
                    valve.default_start(),
                    study.window.transient,
                    &mut Recorder::default(),
                )
                .unwrap();
            o.sampling = Sampling::Steps;
            o.chatter_samples = poppet::sim::ChatterSamples::Motion {
                min_lift: poppet::sweep::STATISTICS_MIN_LIFT,
            };
            o.maxima = true;
            let mut rec = Recorder::default();
            Simulator::new(&m, o)
                .unwrap()
                .run(0.0, pre.y_end, study.window.window, &mut rec)
                .unwrap();
            let peak = rec
                .samples
                .iter()
                .map(|s| s.1[2])
                .fold(f64::NEG_INFINITY, f64::max);
            let (mut area, mut span) = (0.0, 0.0);
            for w in rec.samples.windows(2) {
                let dt = w[1].0 - w[0].0;
                area += 0.5 * (w[0].1[2] + w[1].1[2]) * dt;
                span += dt;
            }
            let mean = area / span;
            assert!(
                (p.peak_pressure_bar - bar(peak)).abs() <= 1e-9 * bar(peak),
                "{name} {dir:?}: peak {} vs {}",
                p.peak_pressure_bar,
                bar(peak)
            );
            assert!(
                (p.mean_pressure_bar - bar(mean)).abs() <= 1e-9 * bar(mean),
                "{name} {dir:?}: mean {} vs {}",
                p.mean_pressure_bar,
                bar(mean)
            );
        }
    }
}

/// Over forty overpressure limits from 0 to 80 %: the verdict passes exactly when the highest
/// pressure is within the limit, the first failing flow never falls as the limit rises, every
/// rising flow below its bracket is within the limit and the sweep flow that closes the
/// bracket is over it.
#[test]
fn the_first_failing_flow_brackets_the_limit_on_the_rising_sweep() {
    let v = example("water-valve-lift.toml");
    let mut last = f64::NEG_INFINITY;
    let mut failing = 0;
    for i in 0..40 {
        let limit = 80.0 * i as f64 / 39.0;
        let mut study = CheckStudy {
            points: 12,
            ..CheckStudy::default()
        };
        study.thresholds.max_overpressure_percent = limit;
        let c = run(&v, &study);
        let set = c.set_pressure_bar;
        let high = |p: &poppet::valve::studies::check::CheckPoint| {
            let h = p.peak_pressure_bar.max(p.transient_peak_pressure_bar);
            100.0 * (h - set) / set
        };
        let over = c
            .verdicts
            .iter()
            .find(|v| v.name == "overpressure")
            .unwrap();
        assert_eq!(
            over.pass,
            Some(over.value.unwrap() <= limit),
            "limit {limit}"
        );
        let Some(first) = over.first_failure_lpm else {
            continue;
        };
        failing += 1;
        let tol = over.first_failure_tol_lpm.unwrap();
        assert!(first >= last, "limit {limit}: {first} after {last}");
        last = first;
        let up: Vec<_> = c
            .points
            .iter()
            .filter(|p| p.direction == Direction::Up && p.q > 0.0)
            .collect();
        for p in &up {
            if p.flow_lpm < first - tol {
                assert!(high(p) <= limit, "limit {limit}: {} l/min over", p.flow_lpm);
            }
        }
        let closing = up.iter().find(|p| p.flow_lpm >= first - 1e-12).unwrap();
        assert!(high(closing) > limit || tol == 0.0, "limit {limit}");
    }
    assert!(failing >= 10, "{failing}");
}

/// A valve made to fail: the hand valve with a seat a quarter the size (the set pressure
/// falls, the overpressure at the same flows rises) fails overall, and the overall verdict
/// names what fails.
#[test]
fn a_valve_made_to_fail_fails_overall_with_its_reasons() {
    let v = hand_with(|p| p.delta *= 0.25);
    let c = run(
        &v,
        &CheckStudy {
            points: 12,
            ..CheckStudy::default()
        },
    );
    assert_eq!(c.overall.pass, Some(false));
    for f in c
        .verdicts
        .iter()
        .filter(|v| v.applies && v.pass == Some(false))
    {
        assert!(c.overall.note.contains(f.name), "{}", c.overall.note);
    }
}
