//! A second model family, four-dimensional: the damped, harmonically forced impact oscillator
//! of COCO's impact demo (Dankowicz & Schilder, *Recipes for Continuation*),
//! `x'' + c x' + k x = A cos ωt` with a wall at `x = d` and restitution `e`, written
//! autonomously with the forcing `(u, v) = (cos ωt, sin ωt)` on an attracting circle
//! (`ρ = u² + v²`, `u' = −ω v + u (1 − ρ)`, `v' = ω u + v (1 − ρ)`). The seat coordinate is the
//! distance to the wall, `p = d − x`, with `w = p'`. Checked against exact results: the
//! period 2π/ω, the circle's own multiplier e^{−2T}, and Liouville's formula with the
//! saltation determinant e² per impact: the oscillator's two multipliers multiply to
//! e^{2m} e^{−cT} for m impacts per period (e² per impact undamped); and grazing of the
//! impacting and non-impacting branches on `A = d √((k − ω²)² + (cω)²)`.

mod common;

use poppet::model::params::{finite, unknown};
use poppet::model::{ImpactingSystem, Parameters, VectorField};
use poppet::orbits::attracting_orbit;
use poppet::sim::SimOptions;
use poppet::sweep::WindowSettings;
use poppet::Error;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Oscillator {
    k: f64,
    c: f64,
    d: f64,
    e: f64,
    a: f64,
    omega: f64,
}

const NAMES: &[&str] = &["k", "c", "d", "e", "a", "omega"];

impl Oscillator {
    fn new(k: f64, c: f64, d: f64, e: f64, a: f64, omega: f64) -> Result<Self, Error> {
        for (n, v) in [
            ("k", k),
            ("c", c),
            ("d", d),
            ("e", e),
            ("a", a),
            ("omega", omega),
        ] {
            finite(n, v)?;
        }
        if !(0.0..1.0).contains(&e) {
            return Err(Error::parameter("e", e, "restitution must lie in [0, 1)"));
        }
        if d <= 0.0 || omega <= 0.0 {
            return Err(Error::parameter("d", d, "d and ω must be > 0"));
        }
        Ok(Oscillator {
            k,
            c,
            d,
            e,
            a,
            omega,
        })
    }

    /// The forcing amplitude at which the non-impacting response just reaches the wall.
    fn grazing_amplitude(&self) -> f64 {
        let w2 = self.omega * self.omega;
        self.d * ((self.k - w2).powi(2) + (self.c * self.omega).powi(2)).sqrt()
    }
}

impl Parameters for Oscillator {
    fn param_names(&self) -> &'static [&'static str] {
        NAMES
    }

    fn param(&self, name: &str) -> Result<f64, Error> {
        match name {
            "k" => Ok(self.k),
            "c" => Ok(self.c),
            "d" => Ok(self.d),
            "e" => Ok(self.e),
            "a" => Ok(self.a),
            "omega" => Ok(self.omega),
            _ => Err(unknown(name, NAMES)),
        }
    }

    fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
        let mut m = *self;
        match name {
            "k" => m.k = value,
            "c" => m.c = value,
            "d" => m.d = value,
            "e" => m.e = value,
            "a" => m.a = value,
            "omega" => m.omega = value,
            _ => return Err(unknown(name, NAMES)),
        }
        Oscillator::new(m.k, m.c, m.d, m.e, m.a, m.omega)
    }
}

impl VectorField<4> for Oscillator {
    fn name(&self) -> &'static str {
        "forced-impact-oscillator"
    }

    fn state_names(&self) -> [&'static str; 4] {
        ["p", "w", "u", "v"]
    }

    fn rhs(&self, y: &[f64; 4]) -> [f64; 4] {
        let [p, w, u, v] = *y;
        let rho = u * u + v * v;
        [
            w,
            -self.c * w + self.k * (self.d - p) - self.a * u,
            -self.omega * v + u * (1.0 - rho),
            self.omega * u + v * (1.0 - rho),
        ]
    }

    fn jacobian(&self, y: &[f64; 4]) -> [[f64; 4]; 4] {
        let [_, _, u, v] = *y;
        let rho = u * u + v * v;
        [
            [0.0, 1.0, 0.0, 0.0],
            [-self.k, -self.c, -self.a, 0.0],
            [0.0, 0.0, 1.0 - rho - 2.0 * u * u, -self.omega - 2.0 * u * v],
            [0.0, 0.0, self.omega - 2.0 * u * v, 1.0 - rho - 2.0 * v * v],
        ]
    }
}

impl ImpactingSystem<4> for Oscillator {
    const POS: usize = 0;
    const VEL: usize = 1;

    fn impact(&self, y: &[f64; 4]) -> [f64; 4] {
        [0.0, -self.e * y[1], y[2], y[3]]
    }

    fn impact_jacobian(&self, _y: &[f64; 4]) -> [[f64; 4]; 4] {
        [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, -self.e, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }

    fn stuck_rhs(&self, y: &[f64; 4]) -> [f64; 4] {
        let f = self.rhs(y);
        [0.0, 0.0, f[2], f[3]]
    }
}

fn oscillator(c: f64, a: f64, omega: f64) -> Oscillator {
    Oscillator::new(1.0, c, 1.0, 0.8, a, omega).unwrap()
}

fn opts() -> SimOptions {
    SimOptions::at_tolerance(1e-11)
}

fn product(m: &[[f64; 2]]) -> (f64, f64) {
    m.iter().fold((1.0, 0.0), |(re, im), z| {
        (re * z[0] - im * z[1], re * z[1] + im * z[0])
    })
}

/// One branch: the frequency, Ag, the model at 1.5 Ag, the branch's points.
type Branch1 = (f64, f64, Oscillator, Vec<poppet::orbits::OrbitPoint>);

/// The period-1 impacting branches, continued down in A from 1.5 Ag, at those of 40 forcing
/// frequencies over [1.05, 3] where a period-1 orbit attracts at 1.5 Ag (27 of them): the
/// frequency, Ag, the model at 1.5 Ag and the branch. Computed once for the tests that use it.
fn period_one_branches() -> &'static [Branch1] {
    use poppet::cont::Settings;
    use poppet::orbits::branch::continue_orbit_to;
    use poppet::orbits::OrbitKind;
    static BRANCHES: std::sync::OnceLock<Vec<Branch1>> = std::sync::OnceLock::new();
    BRANCHES.get_or_init(|| {
        let mut out = Vec::new();
        for i in 0..40 {
            let omega = 1.05 + 0.05 * i as f64;
            let ag = oscillator(0.1, 1.0, omega).grazing_amplitude();
            let m = oscillator(0.1, 1.5 * ag, omega);
            let Ok(orb) = attracting_orbit(
                &m,
                [m.d, 0.0, 1.0, 0.0],
                &opts(),
                &WindowSettings::default(),
            ) else {
                continue;
            };
            let n = orb.period * omega / std::f64::consts::TAU;
            if orb.sticks || orb.impacts_per_period != 1 || (n - 1.0).abs() > 1e-6 {
                continue;
            }
            let y0 = [orb.point[0], orb.point[1], orb.point[2], orb.point[3]];
            let s = Settings {
                step: 0.01 * ag,
                max_step: 0.05 * ag,
                ..Settings::default()
            };
            let b =
                continue_orbit_to(&m, OrbitKind::Impacting(1), &y0, "a", 0.0, &opts(), &s).unwrap();
            out.push((omega, ag, m, b.points));
        }
        out
    })
}

#[test]
fn orbits_of_a_four_dimensional_model_have_their_exact_period_and_multipliers() {
    // 12 forcing frequencies × 3 amplitudes above grazing × damped and undamped: wherever the
    // motion settles on a periodic orbit, it is found by Newton on the impact map of the
    // four-dimensional model, with the exact period, the circle's exact multiplier, and the
    // exact product of multipliers.
    let mut found = 0;
    let mut cases = 0;
    for i in 0..12 {
        let omega = 1.1 + 0.1 * i as f64;
        for c in [0.1, 0.0] {
            let ag = oscillator(c, 1.0, omega).grazing_amplitude();
            for f in [1.05, 1.5, 2.0] {
                cases += 1;
                let m = oscillator(c, f * ag, omega);
                let Ok(orb) = attracting_orbit(
                    &m,
                    [m.d, 0.0, 1.0, 0.0],
                    &opts(),
                    &WindowSettings::default(),
                ) else {
                    continue;
                };
                if orb.sticks {
                    continue;
                }
                found += 1;
                let at = format!("ω = {omega}, c = {c}, A = {f} Ag");
                // The period is a whole number of forcing periods.
                let n = orb.period * omega / (2.0 * std::f64::consts::PI);
                assert!(
                    (n - n.round()).abs() < 1e-8 && n.round() >= 1.0,
                    "{at}: T ω / 2π = {n}"
                );
                let t = orb.period;
                // The forcing circle's own multiplier: radial contraction at rate 2. It can be
                // tiny (e^{-2T}), so it is compared in absolute terms at the Jacobian's accuracy.
                let circle = (-2.0 * t).exp();
                assert_eq!(
                    orb.multipliers[0],
                    [1.0, 0.0],
                    "{at}: the trivial multiplier first"
                );
                let rest = &orb.multipliers[1..];
                let dist = |z: [f64; 2]| (z[0] - circle).hypot(z[1]);
                let k = (0..rest.len())
                    .min_by(|&a, &b| dist(rest[a]).total_cmp(&dist(rest[b])))
                    .unwrap();
                assert!(
                    dist(rest[k]) < 1e-6 * circle + 1e-12,
                    "{at}: no multiplier e^(-2T) = {circle} in {:?}",
                    orb.multipliers
                );
                // The oscillator's own two multipliers: Liouville's formula with the saltation
                // determinant e² per impact gives e^{2m} e^{-cT} (undamped: e² per impact).
                let osc: Vec<[f64; 2]> = rest
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, z)| *z)
                    .collect();
                let mi = orb.impacts_per_period as i32;
                let expected = m.e.powi(2 * mi) * (-c * t).exp();
                let (re, im) = product(&osc);
                assert!(
                    (re - expected).abs() < 1e-6 * expected && im.abs() < 1e-6 * expected,
                    "{at}: the oscillator's multipliers multiply to {re} + {im}i, exact {expected}"
                );
            }
        }
    }
    assert!(
        found * 10 >= cases * 8,
        "periodic orbits at only {found} of {cases} cases"
    );
}

#[test]
fn the_impacting_branch_grazes_on_the_closed_form_curve_at_forty_frequencies() {
    use poppet::cont::Special;
    use poppet::orbits::periodic::fixed_point;
    use poppet::orbits::Section;
    // The period-1 impacting orbit at A = 1.5 Ag continued down in A ends where its impact
    // speed vanishes: on A = d √((k − ω²)² + (cω)²). Every period doubling it reports on the
    // way is genuine: the product of (μ + 1) over its multipliers, re-solved by Newton just
    // before and just after it, changes sign; no point is both a fold and a doubling.
    let branches = period_one_branches();
    for (omega, ag, m, points) in branches {
        let (omega, ag) = (*omega, *ag);
        let g = points.last().unwrap();
        assert_eq!(g.label, Some(Special::Grazing), "ω = {omega}");
        assert!(
            (g.param - ag).abs() < 1e-6 * ag,
            "ω = {omega}: grazing at A = {}, closed form {ag}",
            g.param
        );
        for (k, p) in points.iter().enumerate() {
            if p.label != Some(Special::PeriodDoubling) {
                continue;
            }
            // The doubling's neighbours on the branch, re-solved by Newton: the product of
            // (μ + 1) over the non-trivial multipliers (complex pairs give |μ + 1|² > 0)
            // changes sign across a true doubling.
            let test = |q: &poppet::orbits::OrbitPoint| -> f64 {
                let mq = m.with_param("a", q.param).unwrap();
                let y = [q.state[0], q.state[1], q.state[2], q.state[3]];
                let o = fixed_point(&mq, Section::Impact, &y, 1, &opts()).unwrap();
                let shifted: Vec<[f64; 2]> = o.multipliers[1..]
                    .iter()
                    .map(|z| [z[0] + 1.0, z[1]])
                    .collect();
                product(&shifted).0
            };
            let (before, after) = (test(&points[k - 1]), test(&points[k + 1]));
            assert!(
                before * after < 0.0,
                "ω = {omega}: the doubling at A = {} is not a crossing of −1 (Π(μ + 1): {before}, {after})",
                p.param
            );
        }
        assert!(points.windows(2).all(|w| !(w[0].param == w[1].param
            && w[0].label == Some(Special::Fold)
            && w[1].label == Some(Special::PeriodDoubling))));
    }
    // 27 of the 40 have a period-1 attractor at 1.5 Ag (the others: longer periods or chaos).
    assert!(
        branches.len() >= 25,
        "only {} frequencies had a period-1 attractor",
        branches.len()
    );
}

#[test]
fn the_two_parameter_grazing_curve_follows_the_closed_form() {
    use poppet::cont::{Settings, Special};
    use poppet::orbits::branch::continue_orbit_to;
    use poppet::orbits::curves::{curve, Condition};
    use poppet::orbits::OrbitKind;
    // The smooth (non-impacting) cycle at A = Ag / 2 continued up in A grazes at Ag; from
    // there the grazing curve in (ω, A) is followed over ω in [1.1, 2.4].
    let omega = 1.6;
    let ag = oscillator(0.1, 1.0, omega).grazing_amplitude();
    let m = oscillator(0.1, 0.5 * ag, omega);
    let orb = attracting_orbit(
        &m,
        [0.5, 0.0, 1.0, 0.0],
        &opts(),
        &WindowSettings::default(),
    )
    .unwrap();
    assert_eq!(orb.impacts_per_period, 0);
    let y0 = [orb.point[0], orb.point[1], orb.point[2], orb.point[3]];
    let s = Settings {
        step: 0.02,
        max_step: 0.05 * ag,
        ..Settings::default()
    };
    let b = continue_orbit_to(&m, OrbitKind::Smooth, &y0, "a", 3.0 * ag, &opts(), &s).unwrap();
    let g = b.points.last().unwrap();
    assert_eq!(g.label, Some(Special::Grazing));
    assert!((g.param - ag).abs() < 1e-8 * ag, "{} vs {ag}", g.param);
    let mg = m.with_param("a", g.param).unwrap();
    let c = curve(
        &mg,
        OrbitKind::Smooth,
        Condition::Grazing,
        &[g.state[0], g.state[1], g.state[2], g.state[3]],
        "omega",
        "a",
        (1.1, 2.4),
        (0.0, 10.0),
        &opts(),
        &Settings {
            step: 0.02,
            max_step: 0.05,
            ..Settings::default()
        },
    )
    .unwrap();
    assert!(c.len() > 20);
    let (lo, hi) = c
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.p1), h.max(p.p1))
        });
    assert!(lo <= 1.1 + 1e-9 && hi >= 2.4 - 1e-9, "ω in [{lo}, {hi}]");
    for p in &c {
        let ag = oscillator(0.1, 1.0, p.p1).grazing_amplitude();
        assert!(
            (p.p2 - ag).abs() < 1e-8 * ag,
            "ω = {}: A = {}, closed form {ag}",
            p.p1,
            p.p2
        );
    }
}

/// The same oscillator through the library's adaptor: the user writes only the forced
/// equation for the distance to the wall.
#[derive(Debug, Clone, Copy)]
struct Coco(Oscillator);

impl Parameters for Coco {
    fn param_names(&self) -> &'static [&'static str] {
        NAMES
    }

    fn param(&self, name: &str) -> Result<f64, Error> {
        self.0.param(name)
    }

    fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
        Ok(Coco(self.0.with_param(name, value)?))
    }
}

impl poppet::model::ForcedOscillator for Coco {
    fn name(&self) -> &'static str {
        "coco-impact-oscillator"
    }

    fn omega(&self) -> f64 {
        self.0.omega
    }

    fn restitution(&self) -> f64 {
        self.0.e
    }

    fn accel(&self, p: f64, w: f64, u: f64, _v: f64) -> f64 {
        let o = &self.0;
        -o.c * w + o.k * (o.d - p) - o.a * u
    }

    fn accel_gradient(&self, _p: f64, _w: f64, _u: f64, _v: f64) -> [f64; 4] {
        let o = &self.0;
        [-o.k, -o.c, -o.a, 0.0]
    }
}

#[test]
fn the_forced_adaptor_gives_the_hand_written_model_and_sets_the_circle_apart() {
    use poppet::model::forced::{split_multipliers, start};
    use poppet::model::Autonomous;
    for (omega, f) in [(1.2, 1.5), (1.6, 1.05), (2.0, 2.0), (0.6, 2.0)] {
        let ag = oscillator(0.1, 1.0, omega).grazing_amplitude();
        let hand = oscillator(0.1, f * ag, omega);
        let auto = Autonomous(Coco(hand));
        // The same field (to rounding: 1 − u² − v² is grouped differently).
        for y in [
            [0.3, -0.2, 0.8, 0.1],
            [1.0, 0.0, 1.0, 0.0],
            [0.0, -1.0, 0.6, 0.8],
        ] {
            let (fa, fh) = (auto.rhs(&y), hand.rhs(&y));
            assert!(
                fa.iter().zip(fh).all(|(a, b)| (a - b).abs() < 1e-15),
                "{fa:?} {fh:?}"
            );
            let (ja, jh) = (auto.jacobian(&y), hand.jacobian(&y));
            for (ra, rh) in ja.iter().zip(jh) {
                assert!(ra.iter().zip(rh).all(|(a, b)| (a - b).abs() < 1e-15));
            }
            assert_eq!(auto.impact(&y), hand.impact(&y));
        }
        let a =
            attracting_orbit(&auto, start(1.0, 0.0), &opts(), &WindowSettings::default()).unwrap();
        let b =
            attracting_orbit(&hand, start(1.0, 0.0), &opts(), &WindowSettings::default()).unwrap();
        assert!((a.period - b.period).abs() < 1e-10 * b.period);
        for (za, zb) in a.multipliers.iter().zip(&b.multipliers) {
            assert!((za[0] - zb[0]).hypot(za[1] - zb[1]) < 1e-8, "{za:?} {zb:?}");
        }
        let (circle, osc) = split_multipliers(a.section_multipliers(), a.period);
        assert_eq!(osc.len(), 2);
        let e2m = hand.e.powi(2 * a.impacts_per_period as i32) * (-hand.c * a.period).exp();
        let (re, _) = product(&osc);
        assert!((re - e2m).abs() < 1e-6 * e2m, "ω = {omega}: {re} vs {e2m}");
        assert_eq!(circle, (-2.0 * a.period).exp());
    }
}

#[test]
fn period_doublings_of_the_forced_oscillator_are_seen_by_simulation_on_both_sides() {
    use poppet::cont::Special;
    // Where the impacting branch, continued down in A from 1.5 Ag, reports a period doubling,
    // simulation from the branch's orbit settles on that period-1 orbit on its stable side
    // (just before the doubling), and 2 % past it on the other side it settles on something
    // else (a period-2 orbit or irregular motion).
    let mut seen = 0;
    for (omega, _, m, points) in period_one_branches() {
        let omega = *omega;
        for (k, p) in points.iter().enumerate() {
            if p.label != Some(Special::PeriodDoubling) {
                continue;
            }
            let settle = |a: f64, q: &poppet::orbits::OrbitPoint| {
                let mq = m.with_param("a", a).unwrap();
                let y = [q.state[0], q.state[1], q.state[2], q.state[3]];
                attracting_orbit(&mq, y, &opts(), &WindowSettings::default())
                    .ok()
                    .map(|o| {
                        (
                            o.impacts_per_period,
                            (o.period * omega / std::f64::consts::TAU).round() as usize,
                        )
                    })
            };
            let (before, after) = (&points[k - 1], &points[k + 1]);
            let stable_side = if before.stable { before } else { after };
            assert_eq!(
                settle(stable_side.param, stable_side),
                Some((1, 1)),
                "ω = {omega}: no period-1 attractor on the stable side of the doubling at A = {}",
                p.param
            );
            let other = if before.stable { after } else { before };
            let past = p.param + 0.02 * p.param * (other.param - p.param).signum();
            assert_ne!(
                settle(past, other),
                Some((1, 1)),
                "ω = {omega}: still period 1 at A = {past}, past the doubling at {}",
                p.param
            );
            seen += 1;
        }
    }
    assert!(seen >= 4, "{seen} doublings checked");
}

#[test]
fn preimages_of_the_grazing_set_reach_it_after_exactly_k_impacts() {
    // The generic chatter geometry on the second family: the grazing set of the forced
    // oscillator is the arc of phases θ where the wall pushes it away at rest,
    // k d − A cos θ > 0, at p = w = 0. Each pre-image point, run forwards, hits the wall
    // k − 1 more times and then touches it tangentially at the phase θ = g it came from.
    use poppet::geometry::{preimages, GrazingSet, PreimageOptions, Section};
    use poppet::model::forced::Autonomous;
    use poppet::sim::{Event, Recorder, Simulator};
    let omega = 2.0;
    let base = oscillator(0.1, 1.0, omega);
    let m = Autonomous(Coco(oscillator(0.1, 1.5 * base.grazing_amplitude(), omega)));
    let o = &m.0 .0;
    let theta0 = (o.k * o.d / o.a).acos();
    let point = |g: f64| [0.0, 0.0, g.cos(), g.sin()];
    let span = std::f64::consts::TAU - 2.0 * theta0;
    let set = GrazingSet {
        point: &point,
        lo: theta0 + 1e-3 * span,
        hi: theta0 + (1.0 - 1e-3) * span,
        scales: [None, None, Some(1.0), Some(1.0)],
    };
    let opts = PreimageOptions {
        k_max: 3,
        samples: 80,
        gap: 0.05,
        max_points: 4000,
        t_max: 60.0,
        tol: 1e-11,
        section: Section::Impact,
    };
    let pts = preimages(&m, &set, &opts).unwrap();
    // The local minima of p on the free flight from the post-impact state y, up to the
    // first crossing of the wall.
    let minima = |y: [f64; 4], t_max: f64| common::flight_minima(|z| m.rhs(z), y, t_max);
    let mut checked = 0;
    for k in 1..=3 {
        let ks: Vec<_> = pts.iter().filter(|p| p.k == k).collect();
        assert!(ks.len() >= 10, "{} points of order {k}", ks.len());
        for p in ks.iter().step_by((ks.len() / 8).max(1)) {
            assert_eq!(p.y[0], 0.0);
            assert!(p.y[1] < 0.0, "k = {k}: {:?} is not before an impact", p.y);
            assert!((p.y[2].hypot(p.y[3]) - 1.0).abs() < 1e-8, "{:?}", p.y);
            let mut rec = Recorder::default();
            let mut so = SimOptions::at_tolerance(1e-12);
            so.max_events = 100;
            so.maxima = false;
            Simulator::new(&m, so)
                .unwrap()
                .run(0.0, p.y, 100.0, &mut rec)
                .unwrap();
            let impacts: Vec<[f64; 4]> = rec
                .events
                .iter()
                .filter_map(|e| match e {
                    Event::Impact { after, .. } => Some(*after),
                    _ => None,
                })
                .collect();
            assert!(impacts.len() >= k, "k = {k}: {} impacts", impacts.len());
            let ms = minima(impacts[k - 1], 30.0);
            let touch = ms
                .iter()
                .find(|y| y[0].abs() < 1e-7)
                .unwrap_or_else(|| panic!("k = {k}, g = {}: no tangency in {ms:?}", p.g));
            let phase = touch[3].atan2(touch[2]).rem_euclid(std::f64::consts::TAU);
            assert!(
                (phase - p.g).abs() < 1e-6,
                "k = {k}: touches at phase {phase} instead of {}",
                p.g
            );
            checked += 1;
        }
    }
    assert!(checked >= 20, "{checked} points checked");
    // Plastic impacts cannot be reversed.
    let plastic = Autonomous(Coco(Oscillator { e: 0.0, ..*o }));
    assert!(preimages(&plastic, &set, &opts).is_err());
}

#[test]
fn release_from_the_wall_is_at_the_closed_form_phase() {
    // Held on the wall (p = w = 0) the seat force k d - A u(t), with u = cos(ωt + φ0), is
    // not linear in time; the release is where A cos(ωt + φ0) = k d, at
    // t = (arccos(k d / A) - φ0)/ω. Phases from just after the force turns holding to just
    // before it lets go, three amplitudes and three frequencies.
    use poppet::sim::{Event, Recorder, Simulator};
    let mut checked = 0;
    for a in [1.5, 2.0, 5.0] {
        for omega in [0.5, 1.0, 3.0] {
            let m = oscillator(0.1, a, omega);
            let edge = (m.k * m.d / a).acos();
            for j in 0..8 {
                let phi0 = -edge + 2.0 * edge * (j as f64 + 0.5) / 8.0;
                let y0 = [0.0, 0.0, phi0.cos(), phi0.sin()];
                let mut rec = Recorder::default();
                Simulator::new(&m, opts())
                    .unwrap()
                    .run(0.0, y0, 20.0, &mut rec)
                    .unwrap();
                assert!(
                    matches!(rec.events.first(), Some(Event::Stick { t, .. }) if *t == 0.0),
                    "a {a}, ω {omega}, φ0 {phi0}: {:?}",
                    rec.events.first()
                );
                let t_rel = rec
                    .events
                    .iter()
                    .find_map(|e| match e {
                        Event::Release { t, .. } => Some(*t),
                        _ => None,
                    })
                    .expect("a release");
                let exact = (edge - phi0) / omega;
                assert!(
                    (t_rel - exact).abs() <= 1e-9 * exact.max(1.0),
                    "a {a}, ω {omega}, φ0 {phi0}: release at {t_rel}, closed form {exact}"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 72);
}
