//! Equilibria, stability and Hopf points against closed forms derived here: the valve's
//! equilibrium, its characteristic polynomial, the Routh–Hurwitz condition for the Hopf point,
//! the planar normal form's Lyapunov coefficient, and a textbook fold for the engine.

use nalgebra::DVector;
use poppet::cont::{self, Settings, ZeroProblem};
use poppet::equilibria::{self, hopf, spectrum};
use poppet::model::{HopfNormalForm, Parameters, VectorField};
use poppet::valve::{Valve, ValveParams};
use poppet::Error;

fn valve(q: f64, delta: f64) -> Valve {
    Valve::new(ValveParams {
        q,
        delta,
        ..ValveParams::default()
    })
    .unwrap()
}

/// Characteristic polynomial of the valve's Jacobian at its equilibrium (derived by hand):
/// det(λI − J) = λ³ + a1 λ² + a2 λ + a3 with s = sqrt(y3), c = β y1 / (2 s),
/// a1 = κ + c, a2 = κ c + 1, a3 = c + β s.
fn char_poly(v: &Valve, y1: f64) -> (f64, f64, f64) {
    let p = v.p;
    let s = (y1 + p.delta).sqrt();
    let c = p.beta * y1 / (2.0 * s);
    (p.kappa + c, p.kappa * c + 1.0, c + p.beta * s)
}

/// The Hopf point for fixed δ from the Routh–Hurwitz condition a1 a2 = a3, by bisection in y1.
fn routh_hurwitz_hopf(delta: f64) -> (f64, f64) {
    let v = valve(1.0, delta);
    let g = |y1: f64| {
        let (a1, a2, a3) = char_poly(&v, y1);
        a1 * a2 - a3
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    while g(hi) < 0.0 {
        hi *= 2.0;
    }
    assert!(g(lo) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let y1 = 0.5 * (lo + hi);
    (y1, y1 * (y1 + delta).sqrt())
}

#[test]
fn equilibrium_branch_matches_the_closed_form() {
    let v = valve(0.5, 10.0);
    let b = equilibria::branch(&v, "q", 8.0, None, &Settings::default()).unwrap();
    assert!(b.points.len() > 10);
    for pt in &b.points {
        let (y, q) = (&pt.x[..3], pt.x[3]);
        let exact = valve(q, 10.0).equilibrium_lift();
        assert!(
            (y[0] - exact).abs() < 1e-10 * (1.0 + exact),
            "q = {q}: {} vs {exact}",
            y[0]
        );
        assert!(y[1].abs() < 1e-10);
        assert!((y[2] - (y[0] + 10.0)).abs() < 1e-10);
    }
    let last = b.points.last().unwrap();
    assert!((last.x[3] - 8.0).abs() < 1e-12, "ends at the bound");
}

#[test]
fn eigenvalues_match_the_characteristic_polynomial() {
    for q in [0.3, 2.0, 7.5] {
        let v = valve(q, 10.0);
        let y1 = v.equilibrium_lift();
        let e = equilibria::analyse(&v, &[y1, 0.0, y1 + 10.0]);
        let (a1, a2, a3) = char_poly(&v, y1);
        let l: Vec<nalgebra::Complex<f64>> = e
            .eigenvalues
            .iter()
            .map(|z| nalgebra::Complex::new(z[0], z[1]))
            .collect();
        let sum: nalgebra::Complex<f64> = l.iter().sum();
        let pairs = l[0] * l[1] + l[0] * l[2] + l[1] * l[2];
        let prod = l[0] * l[1] * l[2];
        assert!((sum.re + a1).abs() < 1e-9 * a1.abs() && sum.im.abs() < 1e-9);
        assert!((pairs.re - a2).abs() < 1e-9 * a2.abs());
        assert!((prod.re + a3).abs() < 1e-9 * a3.abs());
        // Eigenvectors: J v = λ v.
        let j = v.jacobian(&[y1, 0.0, y1 + 10.0]);
        for (lam, vec) in l.iter().zip(&e.eigenvectors) {
            let vc: Vec<nalgebra::Complex<f64>> = vec
                .iter()
                .map(|c| nalgebra::Complex::new(c[0], c[1]))
                .collect();
            for r in 0..3 {
                let jv: nalgebra::Complex<f64> = (0..3).map(|c| vc[c] * j[r][c]).sum();
                assert!((jv - lam * vc[r]).norm() < 1e-8 * (1.0 + lam.norm()));
            }
        }
        // Routh–Hurwitz: stable iff a1 a2 > a3 (all a_i > 0 here).
        assert_eq!(e.stable, a1 * a2 > a3, "q = {q}");
    }
}

#[test]
fn bialternate_determinant_is_the_product_of_eigenvalue_sums() {
    let v = valve(2.0, 10.0);
    let y1 = v.equilibrium_lift();
    let a = spectrum::matrix(&v.jacobian(&[y1, 0.0, y1 + 10.0]));
    let l = spectrum::eigenvalues(&a);
    let prod = (l[0] + l[1]) * (l[0] + l[2]) * (l[1] + l[2]);
    let det = spectrum::hopf_test(&a);
    assert!((det - prod.re).abs() < 1e-9 * prod.norm() && prod.im.abs() < 1e-9 * prod.norm());
}

#[test]
fn hopf_points_match_routh_hurwitz() {
    for delta in [1.0, 10.0, 40.0] {
        let v = valve(0.05, delta);
        let (points, _) = hopf::hopf_points(&v, "q", 100.0, None, &Settings::default()).unwrap();
        assert_eq!(points.len(), 1, "δ = {delta}: {points:?}");
        let h = &points[0];
        let q = h.parameters.iter().find(|(n, _)| n == "q").unwrap().1;
        let (y1, q_rh) = routh_hurwitz_hopf(delta);
        assert!(
            (q - q_rh).abs() < 1e-9 * q_rh,
            "δ = {delta}: q = {q} vs {q_rh}"
        );
        assert!((h.y[0] - y1).abs() < 1e-9 * (1.0 + y1));
        // ω² = a2 on the Routh–Hurwitz boundary (the pair is ±i sqrt(a2)).
        let (_, a2, _) = char_poly(&valve(q, delta), h.y[0]);
        assert!(
            (h.omega - a2.sqrt()).abs() < 1e-7 * a2.sqrt(),
            "ω = {} vs {}",
            h.omega,
            a2.sqrt()
        );
    }
}

/// The valve with its exact derivatives hidden: the trait's finite-difference defaults.
#[derive(Clone)]
struct FiniteDifferences(Valve);

impl Parameters for FiniteDifferences {
    fn param_names(&self) -> &'static [&'static str] {
        self.0.param_names()
    }
    fn param(&self, name: &str) -> Result<f64, Error> {
        self.0.param(name)
    }
    fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
        self.0.with_param(name, value).map(FiniteDifferences)
    }
}

impl VectorField<3> for FiniteDifferences {
    fn name(&self) -> &'static str {
        "valve-fd"
    }
    fn state_names(&self) -> [&'static str; 3] {
        self.0.state_names()
    }
    fn rhs(&self, y: &[f64; 3]) -> [f64; 3] {
        self.0.rhs(y)
    }
    fn jacobian(&self, y: &[f64; 3]) -> [[f64; 3]; 3] {
        self.0.jacobian(y)
    }
}

#[test]
fn first_lyapunov_coefficient_agrees_with_finite_difference_forms() {
    // Near δ = 30 l1 is close to zero (a Bautin point): there differences keep only an
    // absolute accuracy, which is why the model gives its derivatives exactly.
    for (delta, abs_tol) in [(2.0, 0.0), (10.0, 0.0), (30.0, 1e-9)] {
        let (y1, q) = routh_hurwitz_hopf(delta);
        let v = valve(q, delta);
        let y = [y1, 0.0, y1 + delta];
        let (w_exact, l1_exact) = hopf::first_lyapunov(&v, &y).unwrap();
        let (w_fd, l1_fd) = hopf::first_lyapunov(&FiniteDifferences(v), &y).unwrap();
        assert!((w_exact - w_fd).abs() < 1e-12 * w_exact);
        assert!(
            (l1_exact - l1_fd).abs() < 1e-5 * l1_exact.abs() + abs_tol,
            "δ = {delta}: exact {l1_exact} vs differences {l1_fd}"
        );
    }
}

#[test]
fn second_and_third_derivatives_match_differences_of_the_jacobian() {
    let v = valve(2.0, 10.0);
    let fd = FiniteDifferences(v);
    let y = [0.7, -0.3, 11.2];
    let (u, w, z) = ([0.3, -1.0, 0.8], [1.1, 0.4, -0.6], [-0.2, 0.9, 1.3]);
    let (a, b) = (v.second(&y, &u, &w), fd.second(&y, &u, &w));
    let (c, d) = (v.third(&y, &u, &w, &z), fd.third(&y, &u, &w, &z));
    for i in 0..3 {
        assert!(
            (a[i] - b[i]).abs() < 1e-8 * (1.0 + a[i].abs()),
            "B: {a:?} vs {b:?}"
        );
        assert!(
            (c[i] - d[i]).abs() < 1e-5 * (1.0 + c[i].abs()),
            "C: {c:?} vs {d:?}"
        );
    }
}

#[test]
fn normal_form_hopf_point_and_lyapunov_coefficient() {
    for (a, omega) in [(-0.7, 2.0), (0.4, 1.5)] {
        let m = HopfNormalForm::new(-1.0, omega, a, 0.3).unwrap();
        let (points, _) = hopf::hopf_points(&m, "alpha", 1.0, None, &Settings::default()).unwrap();
        assert_eq!(points.len(), 1);
        let h = &points[0];
        let alpha = h.parameters.iter().find(|(n, _)| n == "alpha").unwrap().1;
        assert!(alpha.abs() < 1e-12, "Hopf at α = {alpha}");
        assert!((h.omega - omega).abs() < 1e-12);
        assert!(
            (h.l1 - 2.0 * a / omega).abs() < 1e-10,
            "l1 = {} vs {}",
            h.l1,
            2.0 * a / omega
        );
        assert_eq!(h.kind, hopf::HopfKind::of(a));
    }
}

/// x² + λ = 0: a fold at the origin.
struct TextbookFold;

impl ZeroProblem for TextbookFold {
    fn equations(&self) -> usize {
        1
    }
    fn unknown_names(&self) -> Vec<String> {
        vec!["x".into(), "lambda".into()]
    }
    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>, Error> {
        Ok(DVector::from_element(1, x[0] * x[0] + x[1]))
    }
}

#[test]
fn engine_passes_through_a_fold_and_locates_it() {
    let s = Settings {
        fold: Some(1),
        max_points: 60,
        step: 0.05,
        ..Settings::default()
    };
    // Start on the lower half at x = -1 (λ = -1), moving towards larger λ.
    let b = cont::continuation(
        &TextbookFold,
        &DVector::from_vec(vec![-1.0, -1.0]),
        &DVector::from_vec(vec![0.0, 1.0]),
        &s,
    )
    .unwrap();
    let folds = b.special_of(poppet::cont::Special::Fold);
    assert_eq!(folds.len(), 1);
    assert!(
        folds[0].x[0].abs() < 1e-9 && folds[0].x[1].abs() < 1e-12,
        "{:?}",
        folds[0].x
    );
    // It went through: the branch continues on the upper half.
    assert!(b.points.last().unwrap().x[0] > 0.5);
    for p in &b.points {
        assert!((p.x[0] * p.x[0] + p.x[1]).abs() < 1e-10);
    }
}

fn curve() -> poppet::equilibria::hopf_curve::HopfCurve {
    let v = valve(0.01, 1.0);
    poppet::equilibria::hopf_curve::hopf_curve(
        &v,
        "q",
        "delta",
        (0.0, 1e4),
        (0.001, 100.0),
        &Settings::default(),
    )
    .unwrap()
}

fn param(p: &hopf::HopfPoint, name: &str) -> f64 {
    p.parameters.iter().find(|(n, _)| n == name).unwrap().1
}

#[test]
fn hopf_curve_satisfies_routh_hurwitz_and_ends_where_derived() {
    let c = curve();
    assert!(c.points.len() > 50);
    for p in &c.points {
        let (q, delta) = (param(p, "q"), param(p, "delta"));
        let v = valve(q, delta);
        let (a1, a2, a3) = char_poly(&v, p.y[0]);
        assert!((a1 * a2 - a3).abs() < 1e-8 * a3, "δ = {delta}, q = {q}");
        assert!((p.y[0] * (p.y[0] + delta).sqrt() - q).abs() < 1e-10 * (1.0 + q));
    }
    // Lower end: at y1 = 0 the Hopf condition κ(c² + κc + 1) = βs becomes κ = β sqrt(δ), so the
    // curve leaves the positive quadrant at q = 0, δ = (κ/β)².
    let p = ValveParams::default();
    let low = c
        .ends
        .iter()
        .find(|ps| ps.iter().any(|(n, v)| n == "q" && *v == 0.0))
        .expect("an end at q = 0");
    let delta_end = low.iter().find(|(n, _)| n == "delta").unwrap().1;
    assert!(
        (delta_end - (p.kappa / p.beta).powi(2)).abs() < 1e-12,
        "{delta_end}"
    );
    // Upper end on the δ bound.
    assert!(c
        .ends
        .iter()
        .any(|ps| ps.iter().any(|(n, v)| n == "delta" && *v == 100.0)));
}

#[test]
fn bautin_point_agrees_with_an_independent_bisection() {
    let c = curve();
    assert_eq!(c.bautin.len(), 1);
    let b = &c.bautin[0];
    // Independent: l1 at the Routh–Hurwitz Hopf point as a function of δ, bisected.
    let l1_at = |delta: f64| {
        let (y1, q) = routh_hurwitz_hopf(delta);
        hopf::first_lyapunov(&valve(q, delta), &[y1, 0.0, y1 + delta])
            .unwrap()
            .1
    };
    let (mut lo, mut hi) = (20.0, 40.0);
    assert!(l1_at(lo) < 0.0 && l1_at(hi) > 0.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if l1_at(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let delta_b = 0.5 * (lo + hi);
    assert!(
        (param(b, "delta") - delta_b).abs() < 1e-6 * delta_b,
        "{} vs {delta_b}",
        param(b, "delta")
    );
    // Super-critical below, sub-critical above.
    for p in &c.points {
        let d = param(p, "delta");
        if d < 0.99 * delta_b {
            assert_eq!(p.kind, hopf::HopfKind::Supercritical, "δ = {d}");
        } else if d > 1.01 * delta_b {
            assert_eq!(p.kind, hopf::HopfKind::Subcritical, "δ = {d}");
        }
    }
}

#[test]
fn the_hopf_scan_finds_the_routh_hurwitz_point_over_a_dense_grid_of_delta() {
    // The recipe behind `poppet hopf` and `poppet.hopf`: 200 values of δ from 0.5 to 45 (both
    // sides of the Bautin point near δ ≈ 30.3): exactly one Hopf point, on the Routh–Hurwitz
    // boundary; none when the range stops short of it.
    use poppet::valve::studies::HopfScan;
    let scan = HopfScan {
        q_min: 1e-3,
        q_max: 1e3,
    };
    let (mut sup, mut sub) = (0, 0);
    for i in 0..200 {
        let delta = 0.5 + 44.5 * i as f64 / 199.0;
        let v = valve(2.0, delta);
        let points = scan.compute(&v).unwrap();
        assert_eq!(points.len(), 1, "δ = {delta}: {points:?}");
        let q = points[0].param("q");
        let (_, q_rh) = routh_hurwitz_hopf(delta);
        assert!((q - q_rh).abs() < 1e-9 * q_rh, "δ = {delta}: {q} vs {q_rh}");
        match points[0].kind.name() {
            "supercritical" => sup += 1,
            "subcritical" => sub += 1,
            k => panic!("δ = {delta}: {k}"),
        }
        let short = HopfScan {
            q_min: 1e-3,
            q_max: 0.9 * q_rh,
        };
        assert!(short.compute(&v).unwrap().is_empty(), "δ = {delta}");
    }
    assert!(
        sup > 100 && sub > 20,
        "{sup} supercritical, {sub} subcritical"
    );
    for (lo, hi) in [(5.0, 1.0), (f64::NAN, 1.0), (-1.0, 2.0)] {
        let bad = HopfScan {
            q_min: lo,
            q_max: hi,
        };
        assert!(bad.validate(&valve(1.0, 10.0)).unwrap_err().is_bad_input());
    }
}

#[test]
fn stability_follows_routh_hurwitz_on_both_sides_of_the_hopf_point() {
    // 200 flows from a tenth of the Hopf point to three times it, for three preloads: stable
    // exactly where a1 a2 > a3 (a1, a3 > 0 here), on both sides of the point.
    let mut sides = [0, 0];
    for delta in [5.0, 10.0, 20.0] {
        let (_, q_h) = routh_hurwitz_hopf(delta);
        for i in 0..200 {
            let q = q_h * 0.1 * 30f64.powf(i as f64 / 199.0);
            let v = valve(q, delta);
            let y1 = v.equilibrium_lift();
            let e = equilibria::analyse(&v, &[y1, 0.0, y1 + delta]);
            let (a1, a2, a3) = char_poly(&v, y1);
            if ((a1 * a2 - a3) / a3).abs() < 1e-9 {
                continue;
            }
            assert_eq!(
                e.stable,
                a1 * a2 > a3,
                "δ = {delta}, q = {q} (Hopf at {q_h})"
            );
            sides[usize::from(e.stable)] += 1;
        }
    }
    assert!(sides[0] > 100 && sides[1] > 100, "{sides:?}");
}

#[test]
fn a_lyapunov_coefficient_is_refused_away_from_a_hopf_point() {
    // At the equilibrium of a flow 20% off the Hopf point the critical pair has left the
    // imaginary axis: not a Hopf point, on either side.
    for delta in [5.0, 10.0, 20.0] {
        let (_, q_h) = routh_hurwitz_hopf(delta);
        for q in [0.8 * q_h, 1.2 * q_h] {
            let v = valve(q, delta);
            let y1 = v.equilibrium_lift();
            let err = hopf::first_lyapunov(&v, &[y1, 0.0, y1 + delta]).unwrap_err();
            assert!(err.to_string().contains("off the imaginary axis"), "{err}");
            assert!(hopf::HopfPoint::at(&v, &[y1, 0.0, y1 + delta]).is_err());
        }
    }
}

#[test]
fn refinement_converges_to_the_routh_hurwitz_point_from_a_nearby_start() {
    // From the equilibrium at q off the Hopf point by up to 1e-3 (relative), either side,
    // for 40 preloads from 1 to 60 (both sides of the Bautin point near 30), Newton's method
    // on the equilibrium and the Hopf test function lands on the closed-form point
    // a1 a2 = a3 to 1e-10 in q and y1.
    for k in 0..40 {
        let delta = 60f64.powf(k as f64 / 39.0);
        let (y1_h, q_h) = routh_hurwitz_hopf(delta);
        for off in [-1e-3, -1e-5, 1e-5, 1e-3] {
            let v = valve(q_h * (1.0 + off), delta);
            let y1 = v.equilibrium_lift();
            let (m, y) = hopf::refine(&v, "q", &[y1, 0.0, y1 + delta]).unwrap();
            assert!(
                (m.p.q - q_h).abs() <= 1e-10 * q_h,
                "δ = {delta}, off {off:e}: q {} vs {q_h}",
                m.p.q
            );
            assert!(
                (y[0] - y1_h).abs() <= 1e-10 * (1.0 + y1_h),
                "δ = {delta}: y1 {}",
                y[0]
            );
        }
    }
}

#[test]
fn the_hopf_curve_refuses_a_start_outside_its_second_range() {
    use poppet::equilibria::hopf_curve::{hopf_curve, HopfCurveProblem};
    let v = valve(0.01, 10.0);
    for range in [(11.0, 20.0), (1.0, 9.0)] {
        let err =
            hopf_curve(&v, "q", "delta", (0.0, 1e4), range, &Settings::default()).unwrap_err();
        assert!(err.is_bad_input(), "{range:?}: {err}");
    }
    let p = HopfCurveProblem::<Valve, 3>::new(&v, "q", "delta").unwrap();
    assert_eq!(p.unknown_names(), ["y1", "y2", "y3", "q", "delta"]);
}

/// A saddle-node of equilibria: x' = μ − x², y' = −y, whose branch x = ±√μ folds at μ = 0.
#[derive(Clone, Copy)]
struct SaddleNode {
    mu: f64,
}

impl Parameters for SaddleNode {
    fn param_names(&self) -> &'static [&'static str] {
        &["mu"]
    }
    fn param(&self, name: &str) -> Result<f64, Error> {
        match name {
            "mu" => Ok(self.mu),
            n => Err(poppet::model::params::unknown(n, &["mu"])),
        }
    }
    fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
        self.param(name)?;
        Ok(SaddleNode { mu: value })
    }
}

impl VectorField<2> for SaddleNode {
    fn name(&self) -> &'static str {
        "saddle-node"
    }
    fn state_names(&self) -> [&'static str; 2] {
        ["x", "y"]
    }
    fn rhs(&self, y: &[f64; 2]) -> [f64; 2] {
        [self.mu - y[0] * y[0], -y[1]]
    }
    fn jacobian(&self, y: &[f64; 2]) -> [[f64; 2]; 2] {
        [[-2.0 * y[0], 0.0], [0.0, -1.0]]
    }
}

#[test]
fn the_equilibrium_branch_turns_at_a_saddle_node_and_locates_it() {
    // From x = √μ at μ = 1 towards μ = −1: the branch reaches the fold at μ = 0 (x = 0),
    // turns back onto x = −√μ and ends at its bound μ = 1 again; every point on x² = μ.
    for step in [0.01, 0.05, 0.1] {
        let s = Settings {
            step,
            max_step: step,
            max_points: 2000,
            ..Settings::default()
        };
        let b =
            equilibria::branch(&SaddleNode { mu: 1.0 }, "mu", -1.0, Some([1.0, 0.0]), &s).unwrap();
        let folds = b.special_of(cont::Special::Fold);
        assert_eq!(folds.len(), 1, "step {step}: {} folds", folds.len());
        assert!(
            folds[0].x[2].abs() < 1e-9 && folds[0].x[0].abs() < 1e-4,
            "{:?}",
            folds[0].x
        );
        for p in &b.points {
            assert!((p.x[0] * p.x[0] - p.x[2]).abs() < 1e-10, "{:?}", p.x);
        }
        let last = b.points.last().unwrap();
        assert!(last.x[0] < -0.9, "step {step}: ends at {:?}", last.x);
    }
}
