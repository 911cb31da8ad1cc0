//! Studies off the beaten path: the cycle born at the Hopf point is followed to grazing at 200
//! values of δ over [0.05, 100] (both sides of the Bautin point, through the region where its
//! branch folds), and each grazing point is checked against the two-parameter grazing curve
//! re-solved independently at that δ; the chart's curves over several ranges, with no failure;
//! studies stopped by their observer return partial results marked as such; the Hopf start
//! on a second model family (a shifted van der Pol oscillator, both criticalities) against its
//! closed forms.

mod common;

use poppet::cont::{self, BranchStop, Settings, ZeroProblem};
use poppet::orbits::curves::{curve, Condition, CurvePoint, CurveProblem};
use poppet::orbits::{map, OrbitKind, Section};
use poppet::sim::SimOptions;
use poppet::study::{Deadline, HopfCycle, HopfCycleStudy, Observer, Quiet};
use poppet::valve::studies::chart::ChartCurveKind;
use poppet::valve::studies::ChartCurvesStudy;
use poppet::valve::{Valve, ValveParams};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

fn valve(q: f64, delta: f64) -> Valve {
    Valve::new(ValveParams {
        q,
        delta,
        ..ValveParams::default()
    })
    .unwrap()
}

fn hopf_cycle(delta: f64) -> HopfCycle {
    HopfCycleStudy::new("q", 1e4, None)
        .compute(&valve(1e-3, delta), &Quiet)
        .unwrap_or_else(|e| panic!("δ = {delta}: {e}"))
}

/// 200 values over [0.05, 100]: denser where the branch folds (δ in [20, 31]), both sides of
/// the Bautin point (δ ≈ 30.33).
fn deltas() -> Vec<f64> {
    let mut d: Vec<f64> = (0..100)
        .map(|i| 0.05 + (100.0 - 0.05) * i as f64 / 99.0)
        .collect();
    d.extend((0..100).map(|i| 20.0 + 11.0 * (i as f64 + 0.5) / 100.0));
    d
}

/// The grazing curve re-solved at fixed δ = `d` by Newton's method on the extended system
/// (cycle equations plus zero minimum lift) from the nearest point of `curve`.
fn resolve_at(c: &[CurvePoint], d: f64, o: &SimOptions) -> f64 {
    let near = c
        .iter()
        .min_by(|a, b| (a.p2 - d).abs().total_cmp(&(b.p2 - d).abs()))
        .unwrap();
    let m = valve(near.p1, near.p2);
    let problem =
        CurveProblem::<Valve, 3>::new(&m, OrbitKind::Smooth, Condition::Grazing, "q", "delta", *o)
            .unwrap();
    // Unknowns: the section's free coordinates (y1, y3), q, δ; the hyperplane fixes δ.
    let x = nalgebra::DVector::from_vec(vec![near.state[0], near.state[2], near.p1, d]);
    let e = nalgebra::DVector::from_vec(vec![0.0, 0.0, 0.0, 1.0]);
    let s = Settings {
        newton_tol: 1e-9,
        newton_max_iter: 30,
        ..Settings::default()
    };
    let (sol, _) = cont::correct(&problem, &x, &e, &s).unwrap();
    sol[2]
}

#[test]
fn the_hopf_cycle_reaches_grazing_at_200_values_of_delta_and_agrees_with_the_grazing_curve() {
    let o = SimOptions::at_tolerance(1e-10);
    // The grazing curve from one start (δ = 10) over the whole range.
    let g = hopf_cycle(10.0).grazing.unwrap();
    let c = curve(
        &valve(g.param, 10.0),
        OrbitKind::Smooth,
        Condition::Grazing,
        &[g.state[0], g.state[1], g.state[2]],
        "q",
        "delta",
        (0.0, 1e4),
        (0.04, 101.0),
        &o,
        &Settings {
            step: 0.05,
            max_step: 1.0,
            ..Settings::default()
        },
    )
    .unwrap();
    let lo = c.iter().map(|p| p.p2).fold(f64::INFINITY, f64::min);
    let hi = c.iter().map(|p| p.p2).fold(f64::NEG_INFINITY, f64::max);
    assert!(
        lo <= 0.05 && hi >= 100.0,
        "grazing curve spans [{lo}, {hi}]"
    );
    let ds = deltas();
    let results: Vec<(f64, f64, f64, f64)> = std::thread::scope(|sc| {
        let hs: Vec<_> = ds
            .chunks(ds.len() / 2)
            .map(|chunk| {
                let c = &c;
                sc.spawn(move || {
                    chunk
                        .iter()
                        .map(|&d| {
                            let h = hopf_cycle(d);
                            assert_eq!(h.stop, BranchStop::Event, "δ = {d}: {:?}", h.stop);
                            let gz = h
                                .grazing
                                .unwrap_or_else(|| panic!("δ = {d}: no grazing point"));
                            assert!(gz.min_position.abs() < 1e-9, "δ = {d}");
                            let hq = h.hopf.parameters.iter().find(|p| p.0 == "q").unwrap().1;
                            (d, gz.param, resolve_at(c, d, &o), hq)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        hs.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(results.len(), 200);
    let mut subcritical_side = 0;
    for (d, q_branch, q_curve, q_hopf) in results {
        assert!(
            (q_branch - q_curve).abs() <= 1e-6 * q_curve.abs().max(1.0),
            "δ = {d}: grazing at q = {q_branch} on the branch, {q_curve} on the curve"
        );
        // Above the point where the grazing curve crosses the Hopf curve (δ ≈ 29.17), the
        // cycle grazes at flows above the Hopf point.
        if q_branch > q_hopf {
            subcritical_side += 1;
            assert!(d > 29.0, "δ = {d}: grazing above the Hopf flow");
        }
    }
    assert!(subcritical_side > 50);
}

#[test]
fn the_chart_has_every_curve_over_several_ranges() {
    for (dr, expect_fold) in [
        ((1.0, 40.0), true),
        ((1.0, 35.0), true),
        ((1.0, 20.0), false),
    ] {
        let r = ChartCurvesStudy {
            q_range: (0.05, 50.0),
            delta_range: dr,
            ..ChartCurvesStudy::default()
        }
        .compute(&valve(1.0, 10.0), &Quiet)
        .unwrap();
        assert!(r.failures.is_empty(), "{dr:?}: {:?}", r.failures);
        assert!(!r.interrupted);
        let has = |k: ChartCurveKind| r.curves.iter().any(|c| c.kind == k);
        for k in [
            ChartCurveKind::HopfSupercritical,
            ChartCurveKind::Grazing,
            ChartCurveKind::PeriodDoubling,
            ChartCurveKind::StickingOnset,
        ] {
            assert!(has(k), "{dr:?}: no {k:?}");
        }
        assert_eq!(has(ChartCurveKind::Fold), expect_fold, "{dr:?}");
        assert_eq!(has(ChartCurveKind::HopfSubcritical), expect_fold, "{dr:?}");
        // Grazing points re-solved with the one-parameter tools at sample δ.
        let gz: Vec<&(f64, f64)> = r
            .curves
            .iter()
            .filter(|c| c.kind == ChartCurveKind::Grazing)
            .flat_map(|c| c.points.iter())
            .collect();
        for &&(q, d) in gz.iter().step_by(gz.len() / 5 + 1) {
            let g = hopf_cycle(d).grazing.unwrap();
            assert!(
                (g.param - q).abs() < 1e-6 * q.max(1.0),
                "δ = {d}: {q} vs {}",
                g.param
            );
        }
    }
}

/// Raises its flag when a named part starts.
struct StopAt(&'static str, Deadline);

impl Observer for StopAt {
    fn progress(&self, part: &str, _: usize, _: usize) {
        if part == self.0 {
            if let Some(f) = &self.1 .0.cancel {
                f.store(true, Ordering::Relaxed);
            }
        }
    }
    fn watch(&self) -> cont::Watch {
        self.1.watch()
    }
}

#[test]
fn studies_stopped_by_their_observer_return_partial_results() {
    let flag = Arc::new(AtomicBool::new(false));
    let obs = StopAt("cycle", Deadline::on(flag.clone()));
    let h = HopfCycleStudy::new("q", 1e4, None)
        .compute(&valve(1e-3, 10.0), &obs)
        .unwrap();
    assert_eq!(h.stop, BranchStop::Interrupted);
    assert!(h.grazing.is_none() && !h.points.is_empty());

    let flag = Arc::new(AtomicBool::new(false));
    let obs = StopAt("grazing", Deadline::on(flag));
    let r = ChartCurvesStudy {
        delta_range: (1.0, 40.0),
        q_range: (0.05, 50.0),
        ..ChartCurvesStudy::default()
    }
    .compute(&valve(1.0, 10.0), &obs)
    .unwrap();
    assert!(r.interrupted);
    // The Hopf curve came before the stop; nothing after it was computed.
    assert!(r
        .curves
        .iter()
        .any(|c| c.kind == ChartCurveKind::HopfSupercritical));
    assert!(!r
        .curves
        .iter()
        .any(|c| c.kind == ChartCurveKind::Fold || c.kind == ChartCurveKind::StickingOnset));

    // A deadline already past stops a study at once.
    let r = ChartCurvesStudy::default()
        .compute(&valve(1.0, 10.0), &Deadline::at(std::time::Instant::now()))
        .unwrap();
    assert!(r.interrupted);
}

/// `x0² + 1 = 0` has no solution: the corrector's failure is a failed computation, not bad
/// input.
struct NoRoot;

impl ZeroProblem for NoRoot {
    fn equations(&self) -> usize {
        1
    }
    fn unknown_names(&self) -> Vec<String> {
        vec!["x".into(), "p".into()]
    }
    fn residual(
        &self,
        x: &nalgebra::DVector<f64>,
    ) -> Result<nalgebra::DVector<f64>, poppet::Error> {
        Ok(nalgebra::DVector::from_element(1, x[0] * x[0] + 1.0))
    }
}

#[test]
fn a_corrector_that_does_not_converge_is_not_bad_input() {
    let x = nalgebra::DVector::from_vec(vec![0.5, 0.0]);
    let t = nalgebra::DVector::from_vec(vec![0.0, 1.0]);
    let e = cont::correct(&NoRoot, &x, &t, &Settings::default()).unwrap_err();
    assert!(matches!(e, poppet::Error::NoConvergence(_)), "{e:?}");
    assert!(!e.is_bad_input());
    assert!(poppet::Error::parameter("q", -1.0, "must be > 0").is_bad_input());
}

/// A second family with a Hopf point: a van der Pol oscillator about `x = c`, a wall at
/// `x = 0`: `u'' − (μ − σ u²) u' + u = 0` with `u = x − c`. σ = 1 is supercritical (a stable
/// cycle for μ > 0), σ = −1 subcritical (the time reverse of van der Pol with −μ: an unstable
/// cycle for μ < 0). Either way the cycle of amplitude A has μ = σ A²/4 (1 + O(μ²)), and it is
/// symmetric in u, so it grazes the wall exactly when its largest x is 2c.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ShiftedVdp {
    mu: f64,
    sigma: f64,
    c: f64,
}

impl poppet::model::Parameters for ShiftedVdp {
    fn param_names(&self) -> &'static [&'static str] {
        &["mu"]
    }
    fn param(&self, name: &str) -> Result<f64, poppet::Error> {
        match name {
            "mu" => Ok(self.mu),
            n => Err(poppet::model::params::unknown(n, &["mu"])),
        }
    }
    fn with_param(&self, name: &str, value: f64) -> Result<Self, poppet::Error> {
        self.param(name)?;
        Ok(ShiftedVdp { mu: value, ..*self })
    }
}

impl poppet::model::VectorField<2> for ShiftedVdp {
    fn name(&self) -> &'static str {
        "shifted-van-der-pol"
    }
    fn state_names(&self) -> [&'static str; 2] {
        ["x", "v"]
    }
    fn rhs(&self, y: &[f64; 2]) -> [f64; 2] {
        let u = y[0] - self.c;
        [y[1], (self.mu - self.sigma * u * u) * y[1] - u]
    }
    fn jacobian(&self, y: &[f64; 2]) -> [[f64; 2]; 2] {
        let u = y[0] - self.c;
        [
            [0.0, 1.0],
            [
                -2.0 * self.sigma * u * y[1] - 1.0,
                self.mu - self.sigma * u * u,
            ],
        ]
    }
    fn second(&self, y: &[f64; 2], p: &[f64; 2], q: &[f64; 2]) -> [f64; 2] {
        let u = y[0] - self.c;
        [
            0.0,
            -2.0 * self.sigma * (y[1] * p[0] * q[0] + u * (p[0] * q[1] + p[1] * q[0])),
        ]
    }
    fn third(&self, _y: &[f64; 2], p: &[f64; 2], q: &[f64; 2], r: &[f64; 2]) -> [f64; 2] {
        [
            0.0,
            -2.0 * self.sigma * (p[0] * q[0] * r[1] + p[0] * q[1] * r[0] + p[1] * q[0] * r[0]),
        ]
    }
    fn equilibrium_guess(&self) -> Option<[f64; 2]> {
        Some([self.c, 0.0])
    }
}

impl poppet::model::ImpactingSystem<2> for ShiftedVdp {
    const POS: usize = 0;
    const VEL: usize = 1;
    fn impact(&self, y: &[f64; 2]) -> [f64; 2] {
        [0.0, -0.8 * y[1]]
    }
    fn impact_jacobian(&self, _y: &[f64; 2]) -> [[f64; 2]; 2] {
        [[1.0, 0.0], [0.0, -0.8]]
    }
    fn stuck_rhs(&self, _y: &[f64; 2]) -> [f64; 2] {
        [0.0, 0.0]
    }
}

#[test]
fn the_hopf_start_finds_the_side_of_the_cycle_on_a_second_model_family() {
    use poppet::orbits::branch::first_hopf;
    use poppet::orbits::from_hopf::hopf_seed;
    let o = SimOptions::at_tolerance(1e-12);
    let mut worst_seed: f64 = 0.0;
    // The subcritical cycles are unstable, and their multiplier grows like e^{|μ|·T}: past
    // c ≈ 2.2 (multiplier ≈ 3·10⁴ at grazing) single shooting crawls (the branch ends at its
    // point budget without grazing), so that side is tested up to c = 2.
    for (sigma, c_max) in [(1.0, 5.0), (-1.0, 2.0)] {
        for k in 0..20 {
            let c = 0.5 * (c_max / 0.5f64).powf(k as f64 / 19.0);
            let m = ShiftedVdp { mu: -0.5, sigma, c };
            let h = first_hopf(&m, "mu", 0.5).unwrap();
            assert!(h.param("mu").abs() < 1e-9, "Hopf at μ = {}", h.param("mu"));
            assert_eq!(h.l1 < 0.0, sigma > 0.0, "σ = {sigma}: l1 = {}", h.l1);
            // The seed lands on the cycle's side with μ = σ a²/4.
            let s = hopf_seed(&m, &h, "mu", &o).unwrap();
            let expect = sigma * s.amplitude * s.amplitude / 4.0;
            assert!((s.state[0] - c - s.amplitude).abs() < 1e-12);
            // A cycle to the corrector's tolerance (as for the valve in tests/orbits.rs).
            let step = map(&s.model, Section::Maximum, &s.state, &o).unwrap();
            let (gap, norm) = common::return_gap(&step, &s.state);
            let size = 1.0 + s.state[0].abs().max(s.state[1].abs());
            assert!(
                gap <= (norm + 1.0) * 100.0 * 1e-12 * size,
                "σ = {sigma}, c = {c}: the seed returns {gap:e} away (‖DP − I‖ {norm})"
            );
            let rel = (s.model.mu - expect).abs() / expect.abs();
            worst_seed = worst_seed.max(rel);
            assert!(
                rel < 1e-5,
                "σ = {sigma}, c = {c}: μ = {} vs {expect}",
                s.model.mu
            );
            // Followed with its amplitude growing, the cycle grazes where its largest x is 2c.
            let r = HopfCycleStudy {
                tol: 1e-11,
                ..HopfCycleStudy::new("mu", 0.5, None)
            }
            .compute(&m, &Quiet)
            .unwrap();
            assert_eq!(r.stop, BranchStop::Event, "σ = {sigma}, c = {c}");
            let g = r.grazing.unwrap();
            assert!(
                (g.max_position - 2.0 * c).abs() < 1e-7 * c,
                "σ = {sigma}, c = {c}: largest x {} at grazing",
                g.max_position
            );
            assert_eq!(g.param > 0.0, sigma > 0.0);
        }
    }
    assert!(worst_seed > 0.0);
}

#[test]
fn the_impacting_branch_leaves_grazing_on_the_side_where_the_cycle_would_cross_the_seat() {
    use poppet::orbits::branch::impacting_from_grazing;
    // The shifted van der Pol cycle (σ = 1, supercritical) of amplitude a lives at μ = a²/4
    // and grazes the seat at a = c (16 shifts from 0.5 to 5): the impacting orbit continues
    // where the cycle would cross the seat, at larger μ, with its impact speed growing from
    // zero. (For σ = −1 the start finds the impacting orbit at larger μ too, against its
    // first guesses; there is no attractor there to check it by simulation, so that side is
    // not asserted.)
    let o = SimOptions::at_tolerance(1e-11);
    let settings = Settings {
        step: 0.02,
        max_step: 0.1,
        max_points: 30,
        ..Settings::default()
    };
    for k in 0..16 {
        let c = 0.5 * 10f64.powf(k as f64 / 15.0);
        let m = ShiftedVdp {
            mu: -0.5,
            sigma: 1.0,
            c,
        };
        let r = HopfCycleStudy {
            tol: 1e-11,
            ..HopfCycleStudy::new("mu", 0.5, None)
        }
        .compute(&m, &Quiet)
        .unwrap();
        let g = r.grazing.unwrap();
        let born = impacting_from_grazing(&m, &g, "mu", g.param + 0.5 * c * c, &o, &settings)
            .unwrap_or_else(|e| panic!("c = {c}: {e}"));
        assert_eq!(born[0].label, Some(cont::Special::Grazing));
        assert!(born.len() >= 4, "c = {c}: {} points", born.len());
        let early = &born[1..4];
        for p in early {
            assert!(
                p.param > g.param,
                "c = {c}: μ = {} on the wrong side of grazing at {}",
                p.param,
                g.param
            );
        }
        assert!(early.windows(2).all(|w| w[1].amplitude > w[0].amplitude));
        // Independent: past grazing the stable cycle's successor is the attractor, and
        // simulation from the branch's state at the fourth point finds its period.
        let p = &born[3];
        let at = ShiftedVdp { mu: p.param, ..m };
        let sim = poppet::orbits::attracting_orbit(
            &at,
            [p.state[0], p.state[1]],
            &o,
            &poppet::sweep::WindowSettings::default(),
        )
        .unwrap();
        assert!(
            (sim.period - p.period).abs() < 1e-6 * p.period,
            "c = {c}: period {} on the branch, {} simulated",
            p.period,
            sim.period
        );
    }
}

/// `poppet continue --from hopf --delta D` with its figures is this library call (the branch
/// study with the equilibrium for the diagram): it works at 200 values of D over [0.05, 100],
/// narrow branches included (below δ ≈ 2 the cycle grazes within 0.5 of its Hopf point, where
/// the equilibrium's settings were once invalid), and the equilibrium it draws changes
/// stability at the branch's own Hopf point.
#[test]
fn the_branch_from_hopf_with_its_figures_works_at_200_values_of_delta() {
    use poppet::valve::studies::{BranchStart, BranchStudy};
    let ds = deltas();
    let failures: Vec<String> = std::thread::scope(|sc| {
        let hs: Vec<_> = ds
            .chunks(ds.len() / 2)
            .map(|chunk| {
                sc.spawn(move || {
                    let mut bad = Vec::new();
                    for &d in chunk {
                        let study = BranchStudy {
                            with_equilibrium: true,
                            ..BranchStudy::new(BranchStart::Hopf, "q", None)
                        };
                        let r = match study.compute(&valve(2.0, d), &Quiet) {
                            Ok(r) => r,
                            Err(e) => {
                                bad.push(format!("δ = {d}: {e}"));
                                continue;
                            }
                        };
                        let hq = r.hopf.as_ref().unwrap().param("q");
                        let eq = r.equilibrium.as_ref().expect("the equilibrium branch");
                        assert!(eq.points.len() >= 10, "δ = {d}: {} points", eq.points.len());
                        let hopf_on_eq = eq
                            .special
                            .iter()
                            .find(|s| s.kind == cont::Special::Hopf)
                            .unwrap_or_else(|| panic!("δ = {d}: no Hopf point on the equilibrium"));
                        let q_eq = hopf_on_eq.x[3];
                        assert!(
                            (q_eq - hq).abs() <= 1e-6 * hq.max(1.0),
                            "δ = {d}: Hopf at q = {hq}, on the equilibrium at {q_eq}"
                        );
                    }
                    bad
                })
            })
            .collect();
        hs.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    assert!(
        failures.is_empty(),
        "{} failures: {failures:?}",
        failures.len()
    );
}
