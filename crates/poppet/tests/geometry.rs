//! Chatter geometry: pre-images of the grazing set checked by forward integration and against a
//! local analytic approximation near the grazing set; basin classes against closed forms.

mod common;

use poppet::model::VectorField;
use poppet::sim::{Event, Recorder, SimOptions, Simulator};
use poppet::valve::geometry::basins::{fate, Fate};
use poppet::valve::geometry::preimages::{preimages, PreimagePoint, PreimageSettings, Section};
use poppet::valve::{Valve, ValveParams};

fn valve() -> Valve {
    Valve::new(ValveParams {
        q: 0.1,
        delta: 10.0,
        ..ValveParams::default()
    })
    .unwrap()
}

fn settings() -> PreimageSettings {
    PreimageSettings {
        samples: 60,
        gap: 0.05,
        ..PreimageSettings::for_delta(10.0)
    }
}

/// The local minima of y1 on the free flight from a post-impact state `y`, up to the first
/// crossing of the seat or time `t_max`: the state at each.
fn minima(v: &Valve, y: [f64; 3], t_max: f64) -> Vec<[f64; 3]> {
    common::flight_minima(|z| v.rhs(z), y, t_max)
}

#[test]
fn preimages_reach_the_grazing_set_after_exactly_k_impacts() {
    let v = valve();
    let pts = preimages(&v, &settings()).unwrap();
    let mut checked = 0;
    for k in 1..=5 {
        let ks: Vec<&PreimagePoint> = pts.iter().filter(|p| p.k == k).collect();
        assert!(!ks.is_empty(), "no pre-image of order {k}");
        for p in ks.iter().step_by((ks.len() / 6).max(1)) {
            // Forward: the impact at t = 0 is the first of k; after the k-th impact the next
            // flight touches the seat tangentially at y3 = g.
            let mut rec = Recorder::default();
            let mut o = SimOptions::at_tolerance(1e-12);
            o.max_events = 100;
            o.maxima = false;
            let sim = Simulator::new(&v, o).unwrap();
            // Run long enough for k impacts (the backward run took at most t_max).
            sim.run(0.0, p.y, 200.0, &mut rec).unwrap();
            let impacts: Vec<[f64; 3]> = rec
                .events
                .iter()
                .filter_map(|e| match e {
                    Event::Impact { after, .. } => Some(*after),
                    _ => None,
                })
                .collect();
            assert!(
                impacts.len() >= k,
                "k = {k}, g = {}: only {} impacts",
                p.g,
                impacts.len()
            );
            // The flight after the k-th impact touches the seat tangentially at y3 = g, before
            // crossing it anywhere.
            let ms = minima(&v, impacts[k - 1], 50.0);
            let scale = 1.0 + p.g;
            let touch = ms
                .iter()
                .find(|m| m[0].abs() < 1e-7)
                .unwrap_or_else(|| panic!("k = {k}, g = {}: no tangency, minima {ms:?}", p.g));
            assert!(
                (touch[2] - p.g).abs() < 1e-6 * scale,
                "k = {k}: grazes at y3 = {} instead of {}",
                touch[2],
                p.g
            );
            checked += 1;
        }
    }
    assert!(checked >= 20);
}

#[test]
fn first_preimage_near_the_grazing_set_matches_the_local_expansion() {
    // Near G (y3 = δ + a, a small) the backward acceleration is a − βq s (pressure falling at
    // rate βq backwards): the backward flight lasts s = 3a/(βq) and meets the seat with speed
    // 3a²/(2βq) at y3 = δ − 2a. Before the impact the velocity is that divided by −r:
    // (y2, y3) ≈ (−3a²/(2 r β q), δ − 2a), with relative corrections of order a.
    let v = valve();
    let p = v.p;
    let s = PreimageSettings {
        k_max: 1,
        y3_max: p.delta + 0.05,
        samples: 40,
        ..settings()
    };
    let pts = preimages(&v, &s).unwrap();
    let mut n = 0;
    for pt in pts.iter().filter(|pt| pt.g - p.delta > 2e-3) {
        let a = pt.g - p.delta;
        let y2 = -3.0 * a * a / (2.0 * p.r * p.beta * p.q);
        let y3 = p.delta - 2.0 * a;
        assert!(
            (pt.y[1] / y2 - 1.0).abs() < 30.0 * a,
            "a = {a}: y2 = {} vs {y2}",
            pt.y[1]
        );
        assert!(
            (p.delta - pt.y[2]) / (2.0 * a) - 1.0 < 30.0 * a
                && (p.delta - pt.y[2]) / (2.0 * a) - 1.0 > -30.0 * a,
            "a = {a}: y3 = {} vs {y3}",
            pt.y[2]
        );
        n += 1;
    }
    assert!(n > 10);
}

#[test]
fn basin_classes_have_their_defining_properties() {
    let v = valve();
    // Above the opening pressure: no chatter.
    assert_eq!(fate(&v, -0.5, 10.5, 1e-10).unwrap(), Fate::NoChatter);
    // A slow impact far below the opening pressure: the impacts accumulate (complete), with a
    // finite count, long before the pressure can reach δ.
    match fate(&v, -0.01, 5.0, 1e-10).unwrap() {
        Fate::Complete { impacts } => assert!(impacts > 10),
        f => panic!("{f:?}"),
    }
    // A state on the first pre-image (it grazes G after this one impact): incomplete, 1 impact.
    let pts = preimages(
        &v,
        &PreimageSettings {
            k_max: 1,
            ..settings()
        },
    )
    .unwrap();
    let mid = pts[pts.len() / 2];
    let nudge = |f: f64| fate(&v, mid.y[1] * f, mid.y[2], 1e-11).unwrap();
    // Just faster than the pre-image: the flight after the impact clears G and lifts off.
    assert_eq!(nudge(1.01), Fate::Incomplete { impacts: 1 });
    assert!(fate(&v, 0.1, 5.0, 1e-10).is_err());
}

#[test]
fn preimage_curves_lie_on_the_boundaries_between_basin_classes() {
    // Classify a grid of the impact section by (fate, impacts) and measure the fraction of
    // boundary cells between incomplete-chatter regions (fewer than 5 impacts on one side)
    // that lie within one cell of a pre-image of order <= 5.
    let v = valve();
    let (nx, ny) = (90, 90);
    let (x0, x1, y0, y1) = (-0.7, -0.002, 7.0, 10.0);
    let xs: Vec<f64> = (0..nx)
        .map(|i| x0 + (x1 - x0) * i as f64 / (nx - 1) as f64)
        .collect();
    let ys: Vec<f64> = (0..ny)
        .map(|j| y0 + (y1 - y0) * j as f64 / (ny - 1) as f64)
        .collect();
    let label: Vec<Vec<Fate>> = xs
        .iter()
        .map(|x| {
            ys.iter()
                .map(|y| fate(&v, *x, *y, 1e-10).unwrap())
                .collect()
        })
        .collect();
    let pts = preimages(
        &v,
        &PreimageSettings {
            gap: 0.02,
            ..settings()
        },
    )
    .unwrap();
    let (dx, dy) = ((x1 - x0) / (nx - 1) as f64, (y1 - y0) / (ny - 1) as f64);
    let mut near = std::collections::HashSet::new();
    for p in &pts {
        let (i, j) = (
            ((p.y[1] - x0) / dx).round() as i64,
            ((p.y[2] - y0) / dy).round() as i64,
        );
        for a in -1..=1 {
            for b in -1..=1 {
                near.insert((i + a, j + b));
            }
        }
    }
    let (mut total, mut hit) = (0, 0);
    for i in 0..nx - 1 {
        for j in 0..ny - 1 {
            for (a, b) in [(i + 1, j), (i, j + 1)] {
                let (l1, l2) = (label[i][j], label[a][b]);
                if let (Fate::Incomplete { impacts: n1 }, Fate::Incomplete { impacts: n2 }) =
                    (l1, l2)
                {
                    if n1 != n2 && n1.min(n2) < 5 {
                        total += 1;
                        if near.contains(&(i as i64, j as i64))
                            || near.contains(&(a as i64, b as i64))
                        {
                            hit += 1;
                        }
                    }
                }
            }
        }
    }
    let fraction = hit as f64 / total as f64;
    eprintln!("{hit} of {total} boundary cells ({fraction:.3}) within one cell of a pre-image");
    assert!(total > 50, "too few boundary cells: {total}");
    assert!(
        fraction > 0.8,
        "only {hit} of {total} boundary cells ({fraction:.2}) lie on a pre-image"
    );
}

#[test]
fn preimages_on_the_plane_y2_zero_reach_the_grazing_set_after_k_impacts() {
    let v = valve();
    let s = PreimageSettings {
        k_max: 3,
        section: Section::VelocityZero,
        ..settings()
    };
    let pts = preimages(&v, &s).unwrap();
    let mut checked = 0;
    for k in 1..=3 {
        let ks: Vec<&PreimagePoint> = pts.iter().filter(|p| p.k == k).collect();
        assert!(!ks.is_empty());
        for p in ks.iter().step_by((ks.len() / 5).max(1)) {
            assert!(p.y[0] > 0.0 && p.y[1] == 0.0);
            let mut rec = Recorder::default();
            let mut o = SimOptions::at_tolerance(1e-12);
            o.max_events = 100;
            o.maxima = false;
            Simulator::new(&v, o)
                .unwrap()
                .run(0.0, p.y, 200.0, &mut rec)
                .unwrap();
            let impacts: Vec<[f64; 3]> = rec
                .events
                .iter()
                .filter_map(|e| match e {
                    Event::Impact { after, .. } => Some(*after),
                    _ => None,
                })
                .collect();
            assert!(impacts.len() >= k);
            let ms = minima(&v, impacts[k - 1], 50.0);
            let touch = ms
                .iter()
                .find(|m| m[0].abs() < 1e-7)
                .unwrap_or_else(|| panic!("k = {k}, g = {}: no tangency, minima {ms:?}", p.g));
            assert!((touch[2] - p.g).abs() < 1e-6 * (1.0 + p.g));
            checked += 1;
        }
    }
    assert!(checked >= 10);
}

/// With the flow shut (q = 0), and with a trickle (q = 1e-9), the pressure cannot climb to δ
/// during chatter (it grows at most at βq), so every state below δ on the impact section
/// chatters to rest: over a 30 × 30 grid of speeds and pressures, at two precompressions,
/// every fate is complete, each found without running out the bound of 10⁴ time units of
/// sticking (the whole grid in well under a second of sticking steps).
#[test]
fn with_no_flow_every_chatter_completes_and_is_found_at_once() {
    for (q, delta) in [(0.0, 10.0), (1e-9, 10.0), (0.0, 20.0)] {
        let v = Valve::new(ValveParams {
            q,
            delta,
            ..ValveParams::default()
        })
        .unwrap();
        for i in 0..30 {
            let y2 = -1.0 + 0.995 * i as f64 / 29.0;
            for j in 0..30 {
                let y3 = delta * (0.02 + 0.97 * j as f64 / 29.0);
                match fate(&v, y2, y3, 1e-10).unwrap() {
                    Fate::Complete { impacts } => assert!(impacts > 0, "({y2}, {y3})"),
                    f => panic!("q = {q}, ({y2}, {y3}): {f:?}"),
                }
            }
        }
    }
}
