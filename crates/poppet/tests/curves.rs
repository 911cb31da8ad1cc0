//! Two-parameter curves: each curve point satisfies its defining condition when re-solved
//! independently at fixed δ with the one-parameter tools.

use poppet::cont::Settings;
use poppet::cont::Special;
use poppet::orbits::branch::hopf_cycle_grazing;
use poppet::orbits::curves::{curve, Condition};
use poppet::orbits::{
    attracting_orbit, continue_orbit, fixed_point, OrbitKind, OrbitPoint, Section,
};
use poppet::sim::SimOptions;
use poppet::sweep::WindowSettings;
use poppet::valve::{Valve, ValveParams};

fn valve(q: f64, delta: f64) -> Valve {
    Valve::new(ValveParams {
        q,
        delta,
        ..ValveParams::default()
    })
    .unwrap()
}

fn opts() -> SimOptions {
    SimOptions::at_tolerance(1e-11)
}

/// The grazing point of the Hopf cycle at fixed δ, by one-parameter continuation.
fn grazing_at(delta: f64) -> OrbitPoint {
    hopf_cycle_grazing(&valve(0.05, delta), "q", 200.0, 0.01, &opts()).unwrap()
}

#[test]
fn grazing_curve_matches_one_parameter_grazing_points() {
    let g = grazing_at(10.0);
    let start = valve(g.param, 10.0);
    let y = [g.state[0], g.state[1], g.state[2]];
    let settings = Settings {
        step: 0.05,
        max_step: 1.0,
        ..Settings::default()
    };
    let c = curve(
        &start,
        OrbitKind::Smooth,
        Condition::Grazing,
        &y,
        "q",
        "delta",
        (0.0, 1e3),
        (4.0, 25.0),
        &opts(),
        &settings,
    )
    .unwrap();
    assert!(c.len() > 10);
    // Re-solve at the δ of curve points near 5 and 20 (no interpolation).
    for target in [5.0, 20.0] {
        let p = c
            .iter()
            .min_by(|a, b| (a.p2 - target).abs().total_cmp(&(b.p2 - target).abs()))
            .unwrap();
        let q1 = grazing_at(p.p2).param;
        assert!(
            (p.p1 - q1).abs() < 1e-6 * q1,
            "δ = {}: curve q = {} vs re-solved {q1}",
            p.p2,
            p.p1
        );
    }
}

#[test]
fn period_doubling_curve_matches_one_parameter_doublings() {
    // The lower doubling of the period-1 impacting orbit at δ = 10.
    let v = valve(2.0, 10.0);
    let orbit =
        attracting_orbit(&v, [0.1, 0.0, 10.0], &opts(), &WindowSettings::default()).unwrap();
    let y = [orbit.point[0], orbit.point[1], orbit.point[2]];
    let s1 = Settings {
        step: 0.02,
        max_step: 0.2,
        stop_at: vec![Special::PeriodDoubling],
        ..Settings::default()
    };
    let b = continue_orbit(&v, OrbitKind::Impacting(1), &y, "q", 0.5, &opts(), &s1).unwrap();
    let pd = b.last().unwrap();
    assert_eq!(pd.label, Some(Special::PeriodDoubling));
    let start = valve(pd.param, 10.0);
    let ypd = [pd.state[0], pd.state[1], pd.state[2]];
    let settings = Settings {
        step: 0.05,
        max_step: 0.5,
        ..Settings::default()
    };
    let c = curve(
        &start,
        OrbitKind::Impacting(1),
        Condition::PeriodDoubling,
        &ypd,
        "q",
        "delta",
        (0.05, 50.0),
        (8.0, 12.0),
        &opts(),
        &settings,
    )
    .unwrap();
    // Re-solve at the δ of a curve point near 12 with the one-parameter tools: the period-1
    // orbit near the curve, continued in q until it doubles.
    let near = c
        .iter()
        .min_by(|a, b| (a.p2 - 11.5).abs().total_cmp(&(b.p2 - 11.5).abs()))
        .unwrap();
    let delta = near.p2;
    let m = valve(near.p1 * 1.05, delta);
    let seed = [0.0, near.state[1], near.state[2]];
    let o1 = fixed_point(&m, Section::Impact, &seed, 1, &opts()).unwrap();
    let y1 = [o1.point[0], o1.point[1], o1.point[2]];
    let b = continue_orbit(&m, OrbitKind::Impacting(1), &y1, "q", 0.5, &opts(), &s1).unwrap();
    let pd12 = b.last().unwrap();
    assert_eq!(pd12.label, Some(Special::PeriodDoubling));
    assert!(
        (near.p1 - pd12.param).abs() < 1e-6 * pd12.param,
        "curve q = {} vs re-solved {}",
        near.p1,
        pd12.param
    );
}

/// The curves bound the regimes: just either side of a point of each curve, simulation finds
/// different attractors (stable valve / oscillation across the Hopf curve, oscillation without
/// / with impacts across the grazing curve, period 1 / period 2 across the period-doubling
/// curve).
#[test]
fn the_curves_bound_the_regimes_simulation_finds() {
    use poppet::equilibria::hopf::hopf_points;
    use poppet::sweep::{attractor, Class};
    let class_at = |q: f64, delta: f64| -> Class {
        let m = valve(q, delta);
        attractor(&m, [0.1, 0.0, delta], &opts(), &WindowSettings::default())
            .unwrap()
            .class
    };
    let near_equilibrium = |q: f64, delta: f64| -> Class {
        let m = valve(q, delta);
        let y1 = m.equilibrium_lift();
        let w = WindowSettings {
            transient: 2000.0,
            ..WindowSettings::default()
        };
        attractor(&m, [y1 * 1.01, 0.0, y1 + delta], &opts(), &w)
            .unwrap()
            .class
    };
    // Hopf curve, at a point of the curve (δ = 12).
    let (hs, _) = hopf_points(&valve(1.0, 12.0), "q", 50.0, None, &Settings::default()).unwrap();
    let qh = hs[0].parameters.iter().find(|(n, _)| n == "q").unwrap().1;
    assert_eq!(near_equilibrium(qh * 1.03, 12.0), Class::Equilibrium);
    assert_eq!(near_equilibrium(qh * 0.97, 12.0), Class::Periodic);
    // Grazing curve: the point nearest δ = 12 on the curve continued from δ = 10.
    let g = grazing_at(10.0);
    let settings = Settings {
        step: 0.05,
        max_step: 1.0,
        ..Settings::default()
    };
    let c = curve(
        &valve(g.param, 10.0),
        OrbitKind::Smooth,
        Condition::Grazing,
        &[g.state[0], g.state[1], g.state[2]],
        "q",
        "delta",
        (0.0, 1e3),
        (8.0, 14.0),
        &opts(),
        &settings,
    )
    .unwrap();
    let p = c
        .iter()
        .min_by(|a, b| (a.p2 - 12.0).abs().total_cmp(&(b.p2 - 12.0).abs()))
        .unwrap();
    assert_eq!(class_at(p.p1 * 1.01, p.p2), Class::Periodic);
    // Below it the motion impacts (the impacting orbit born at grazing is unstable there, so
    // the attractor may be irregular, but it hits the seat).
    let below = attractor(
        &valve(p.p1 * 0.99, p.p2),
        [0.1, 0.0, p.p2],
        &opts(),
        &WindowSettings::default(),
    )
    .unwrap();
    assert!(
        below.impacts > 0 && below.class != Class::Periodic,
        "below the grazing curve the motion impacts: {:?}",
        below.class
    );
    // Period-doubling curve of the period-1 orbit: the point nearest δ = 11.
    let v = valve(2.0, 10.0);
    let orbit =
        attracting_orbit(&v, [0.1, 0.0, 10.0], &opts(), &WindowSettings::default()).unwrap();
    let s1 = Settings {
        step: 0.02,
        max_step: 0.2,
        stop_at: vec![Special::PeriodDoubling],
        ..Settings::default()
    };
    let y = [orbit.point[0], orbit.point[1], orbit.point[2]];
    let b = continue_orbit(&v, OrbitKind::Impacting(1), &y, "q", 0.5, &opts(), &s1).unwrap();
    let pd = b.last().unwrap();
    let c = curve(
        &valve(pd.param, 10.0),
        OrbitKind::Impacting(1),
        Condition::PeriodDoubling,
        &[pd.state[0], pd.state[1], pd.state[2]],
        "q",
        "delta",
        (0.05, 50.0),
        (8.0, 12.0),
        &opts(),
        &Settings {
            step: 0.05,
            max_step: 0.5,
            ..Settings::default()
        },
    )
    .unwrap();
    let p = c
        .iter()
        .min_by(|a, b| (a.p2 - 11.0).abs().total_cmp(&(b.p2 - 11.0).abs()))
        .unwrap();
    assert_eq!(class_at(p.p1 * 1.02, p.p2), Class::ImpactingPeriodic(1));
    assert_eq!(class_at(p.p1 * 0.98, p.p2), Class::ImpactingPeriodic(2));
}

/// The fold of smooth cycles above the Bautin point: started from the fold on the branch
/// from the Hopf point at δ = 35, the fold curve ends at the Bautin point of the Hopf curve,
/// and a point of it re-solved at its δ with the one-parameter tools is the fold found there.
#[test]
fn the_fold_curve_of_cycles_emanates_from_the_bautin_point() {
    use poppet::equilibria::hopf_curve::hopf_curve;
    let o = SimOptions::at_tolerance(1e-10);
    let fold_at = |delta: f64| -> OrbitPoint {
        poppet::orbits::curves::fold_of_hopf_cycles(&valve(1e-3, delta), "q", 1e3, &o).unwrap()
    };
    let f = fold_at(35.0);
    let c = curve(
        &valve(f.param, 35.0),
        OrbitKind::Smooth,
        Condition::Fold,
        &[f.state[0], f.state[1], f.state[2]],
        "q",
        "delta",
        (0.0, 1e4),
        (5.0, 50.0),
        &o,
        &Settings {
            step: 0.05,
            max_step: 1.0,
            ..Settings::default()
        },
    )
    .unwrap();
    let hc = hopf_curve(
        &valve(1e-3, 10.0),
        "q",
        "delta",
        (0.0, 1e4),
        (1.0, 50.0),
        &Settings::default(),
    )
    .unwrap();
    let b = &hc.bautin[0];
    let (qb, db) = (
        b.parameters.iter().find(|(n, _)| n == "q").unwrap().1,
        b.parameters.iter().find(|(n, _)| n == "delta").unwrap().1,
    );
    // Followed down from δ = 35 the fold turns near δ = 20 (a second fold of cycles comes
    // back up) and ends where its cycles vanish: at the Bautin point.
    let end = c
        .iter()
        .find(|p| p.label == Some(Special::Bautin))
        .expect("the fold curve ends where its cycles vanish");
    // The curve stops where the cycles have shrunk to 1% of their size at the start; their
    // size goes like the square root of the distance to the Bautin point, so that is about
    // 0.04 short of it (2% stops 0.15 short: a factor 4, as the square root says).
    assert!(
        (end.p1 - qb).abs() < 0.05 && (end.p2 - db).abs() < 0.05,
        "the fold curve ends at ({}, {}), the Bautin point is ({qb}, {db})",
        end.p1,
        end.p2
    );
    assert!(
        c.iter().any(|p| p.label == Some(Special::Fold)),
        "it turns in δ"
    );
    // A point of the curve near δ = 40, re-solved with the one-parameter tools at its δ.
    let p = c
        .iter()
        .min_by(|x, y| (x.p2 - 40.0).abs().total_cmp(&(y.p2 - 40.0).abs()))
        .unwrap();
    let f40 = fold_at(p.p2);
    assert!(
        (f40.param - p.p1).abs() < 1e-5 * p.p1,
        "curve q = {} vs re-solved {}",
        p.p1,
        f40.param
    );
}

#[test]
fn crossings_of_two_polylines_are_where_their_segments_meet() {
    use poppet::orbits::curves::crossings;
    // Two diagonals of a 2 × 2 square, and a zigzag against a line: closed-form points.
    let x = crossings(&[(0.0, 0.0), (2.0, 2.0)], &[(0.0, 2.0), (2.0, 0.0)]);
    assert_eq!(x.len(), 1);
    assert!(
        (x[0].0 - 1.0).abs() < 1e-15 && (x[0].1 - 1.0).abs() < 1e-15,
        "{x:?}"
    );
    let zigzag = [(0.0, 0.0), (1.0, 3.0), (2.0, 0.0), (3.0, 3.0)];
    let line = [(-1.0, 1.5), (4.0, 1.5)];
    let mut x = crossings(&zigzag, &line);
    x.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert_eq!(x.len(), 3, "{x:?}");
    for (p, want) in x.iter().zip([0.5, 1.5, 2.5]) {
        assert!(
            (p.0 - want).abs() < 1e-12 && (p.1 - 1.5).abs() < 1e-12,
            "{p:?} vs {want}"
        );
    }
}

#[test]
fn crossings_of_random_segments_agree_with_the_orientation_test() {
    use poppet::orbits::curves::crossings;
    // 4 000 pairs of segments from a fixed pseudo-random sequence, many whose lines cross
    // outside one segment or the other: a crossing is reported exactly when each segment's
    // ends lie on opposite sides of the other's line (orientation signs), and on both.
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
    };
    let orient = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| {
        (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
    };
    let mut met = 0;
    for _ in 0..4000 {
        let s = [(next(), next()), (next(), next())];
        let t = [(next(), next()), (next(), next())];
        let x = crossings(&s, &t);
        let meets = orient(s[0], s[1], t[0]) * orient(s[0], s[1], t[1]) < 0.0
            && orient(t[0], t[1], s[0]) * orient(t[0], t[1], s[1]) < 0.0;
        assert_eq!(x.len(), usize::from(meets), "{s:?} {t:?}: {x:?}");
        if let Some(p) = x.first() {
            met += 1;
            // On both segments: collinear with each (relative to the segment's length).
            for seg in [s, t] {
                let len = (seg[1].0 - seg[0].0).hypot(seg[1].1 - seg[0].1);
                assert!(
                    orient(seg[0], seg[1], *p).abs() <= 1e-12 * len,
                    "{p:?} off {seg:?}"
                );
            }
        }
    }
    assert!(met > 500 && met < 3500, "{met}");
}
