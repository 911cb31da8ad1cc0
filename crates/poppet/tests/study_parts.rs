//! The studies that moved into the library (branch, curve, diagram, map), each checked against
//! an independent computation: the smooth cycle's grazing point (reached from the Hopf point
//! through smooth cycles) against the impacting branch's grazing end (reached from an
//! impacting orbit through impacting orbits); a period doubling found from many starts; a
//! two-parameter curve against the one-parameter study at δ values along it; map cells
//! against the stability of the equilibrium.

use poppet::cont::Special;
use poppet::equilibria;
use poppet::orbits::OrbitPoint;
use poppet::study::{Deadline, HopfCycleStudy, Quiet};
use poppet::sweep::{Axis, Grid, WindowSettings};
use poppet::valve::studies::{
    BranchFamily, BranchStart, BranchStudy, CurveKind, CurveStudy, DiagramPart, DiagramStudy,
    MapStudy,
};
use poppet::valve::{Valve, ValveParams};

fn valve(q: f64, delta: f64) -> Valve {
    Valve::new(ValveParams {
        q,
        delta,
        ..ValveParams::default()
    })
    .unwrap()
}

/// The reference valve without damping (κ = 0) at δ = 10.5: its period-1 branch has no
/// period doubling.
fn undamped(q: f64) -> Valve {
    Valve::new(ValveParams {
        kappa: 0.0,
        q,
        delta: 10.5,
        ..ValveParams::default()
    })
    .unwrap()
}

fn labelled(pts: &[OrbitPoint], k: Special) -> Vec<f64> {
    pts.iter()
        .filter(|p| p.label == Some(k))
        .map(|p| p.param)
        .collect()
}

#[test]
fn the_diagram_s_two_routes_to_grazing_meet_and_its_parts_are_consistent() {
    let study = DiagramStudy {
        impacting_range: Some((0.3, 9.0)),
        impacting_starts: vec![2.0],
        switch: true,
        ..DiagramStudy::new((0.05, 10.0), 12)
    };
    let d = study.compute(&valve(2.0, 10.0), &Quiet).unwrap();
    assert!(d.failures.is_empty(), "{:?}", d.failures);
    assert!(!d.interrupted);
    // The smooth cycle ends where it grazes, and the impacting orbit continued up ends at the
    // same grazing orbit from the other side: two independent continuations.
    let smooth = labelled(&d.smooth, Special::Grazing);
    let (k, imp) = d.impacting.as_ref().unwrap();
    assert_eq!(*k, 1);
    let imp_graze = labelled(imp, Special::Grazing);
    assert_eq!(smooth.len(), 1, "{smooth:?}");
    assert_eq!(imp_graze.len(), 1, "{imp_graze:?}");
    assert!(
        (smooth[0] - imp_graze[0]).abs() < 1e-6,
        "smooth cycle grazes at q = {}, impacting branch at q = {}",
        smooth[0],
        imp_graze[0]
    );
    // The equilibrium's Hopf point: the start of the smooth cycle's branch, and where the
    // equilibrium's stability changes.
    let hopf: Vec<f64> = d
        .equilibrium
        .iter()
        .filter(|p| p.label == Some(Special::Hopf))
        .map(|p| p.q)
        .collect();
    assert_eq!(hopf.len(), 1);
    let h = HopfCycleStudy::new("q", 1e4, None)
        .compute(&valve(1e-3, 10.0), &Quiet)
        .unwrap();
    assert!((hopf[0] - h.hopf.param("q")).abs() < 1e-8);
    for p in &d.equilibrium {
        if (p.q - hopf[0]).abs() > 1e-3 {
            assert_eq!(p.stable, p.q > hopf[0], "q = {}", p.q);
        }
    }
    // The doubled branch is born at a period doubling of the period-1 branch: continued from
    // the switch point back to the doubling, it ends on the single orbit there (its impact
    // speed and twice its period), which the single branch located independently.
    let pds: Vec<&OrbitPoint> = imp
        .iter()
        .filter(|p| p.label == Some(Special::PeriodDoubling))
        .collect();
    let (k2, doubled) = d.doubled.as_ref().unwrap();
    assert_eq!(*k2, 2);
    let born = doubled.first().unwrap();
    let pd = pds
        .iter()
        .min_by(|a, b| {
            (a.param - born.param)
                .abs()
                .total_cmp(&(b.param - born.param).abs())
        })
        .unwrap();
    assert!(
        (pd.param - born.param).abs() < 1e-6
            && (pd.amplitude - born.amplitude).abs() < 1e-3
            && (2.0 * pd.period - born.period).abs() < 1e-4,
        "doubled branch starts at q = {}, |y2| = {}, T = {}; the doubling at q = {}, |y2| = {}, T = {}",
        born.param, born.amplitude, born.period, pd.param, pd.amplitude, pd.period
    );
    // Both sweeps reported samples over the whole range.
    assert!(d.samples.iter().any(|s| s.q < 0.1) && d.samples.iter().any(|s| s.q > 9.9));
}

#[test]
fn a_diagram_stopped_before_it_starts_is_marked_interrupted() {
    let d = DiagramStudy::new((0.05, 10.0), 40)
        .compute(&valve(2.0, 10.0), &Deadline::at(std::time::Instant::now()))
        .unwrap();
    assert!(d.interrupted);
    assert!(d.smooth.is_empty() && d.impacting.is_none());
}

#[test]
fn a_diagram_with_no_impacting_start_in_range_says_so() {
    let study = DiagramStudy {
        impacting_starts: vec![50.0],
        ..DiagramStudy::new((8.0, 9.0), 4)
    };
    let d = study.compute(&valve(8.5, 10.0), &Quiet).unwrap();
    assert!(d.failures.iter().any(|f| f.part == DiagramPart::Impacting));
}

#[test]
fn the_period_doubling_is_the_same_from_twenty_starts() {
    // The period-1 orbit followed up in q from 20 starts over [1.6, 5.5] at δ = 10: every
    // branch meets its first period doubling at the same flow.
    let mut found = Vec::new();
    for i in 0..20 {
        let q = 1.6 + 3.9 * i as f64 / 19.0;
        let study = BranchStudy {
            stop_at: vec![Special::PeriodDoubling],
            ..BranchStudy::new(BranchStart::Orbit, "q", Some(9.0))
        };
        let r = study
            .compute(&valve(q, 10.0), &Quiet)
            .unwrap_or_else(|e| panic!("q = {q}: {e}"));
        assert_eq!(r.family, BranchFamily::Impacting(1), "q = {q}");
        let pd = labelled(&r.points, Special::PeriodDoubling);
        assert_eq!(pd.len(), 1, "q = {q}: {pd:?}");
        found.push(pd[0]);
    }
    let (lo, hi) = found
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    assert!(hi - lo < 1e-6, "period doublings from 20 starts: {found:?}");
}

#[test]
fn a_branch_study_checks_its_recipe_before_any_work() {
    let v = valve(2.0, 10.0);
    for s in [
        BranchStudy::new(BranchStart::Orbit, "q", None),
        BranchStudy::new(BranchStart::Orbit, "nope", Some(3.0)),
        BranchStudy::new(BranchStart::Orbit, "q", Some(f64::NAN)),
        BranchStudy {
            stop_at: vec![Special::Bautin],
            ..BranchStudy::new(BranchStart::Hopf, "q", None)
        },
        BranchStudy {
            through_grazing: true,
            ..BranchStudy::new(BranchStart::Hopf, "q", None)
        },
    ] {
        let e = s.validate(&v).unwrap_err();
        assert!(e.is_bad_input(), "{e}");
    }
}

#[test]
fn the_grazing_curve_study_agrees_with_the_one_parameter_study_along_it() {
    let r = CurveStudy::new(CurveKind::Grazing, (4.0, 16.0))
        .compute(&valve(2.0, 10.0), &Quiet)
        .unwrap();
    assert!(r.points.len() > 5);
    let (lo, hi) = r
        .points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.p2), h.max(p.p2))
        });
    assert!(lo <= 4.0 + 1e-9 && hi >= 16.0 - 1e-9, "δ in [{lo}, {hi}]");
    // At five of the curve's points (their own δ), the one-parameter study (Hopf point,
    // cycle, grazing located on the branch) lands on the curve's q.
    let n = r.points.len();
    for k in 1..=5 {
        let p = &r.points[k * (n - 1) / 6];
        let g = HopfCycleStudy::new("q", 1e4, None)
            .compute(&valve(1e-3, p.p2), &Quiet)
            .unwrap()
            .grazing
            .unwrap()
            .param;
        assert!(
            (p.p1 - g).abs() < 1e-6 * (1.0 + g),
            "δ = {}: curve q = {}, study q = {g}",
            p.p2,
            p.p1
        );
    }
}

#[test]
fn the_period_doubling_curve_passes_through_the_branch_s_doubling() {
    let v = valve(2.0, 10.0);
    let r = CurveStudy::new(CurveKind::PeriodDoubling, (9.0, 11.0))
        .compute(&v, &Quiet)
        .unwrap();
    let b = BranchStudy {
        stop_at: vec![Special::PeriodDoubling],
        ..BranchStudy::new(BranchStart::Orbit, "q", Some(1e-3))
    }
    .compute(&v, &Quiet)
    .unwrap();
    let pd = labelled(&b.points, Special::PeriodDoubling)[0];
    let at10 = r
        .points
        .iter()
        .min_by(|a, b| (a.p2 - 10.0).abs().total_cmp(&(b.p2 - 10.0).abs()))
        .unwrap();
    assert!((at10.p2 - 10.0).abs() < 1e-12, "the curve starts at δ = 10");
    assert!((at10.p1 - pd).abs() < 1e-8, "{} vs {pd}", at10.p1);
}

#[test]
fn curve_studies_check_their_ranges() {
    let v = valve(2.0, 10.0);
    for range in [
        (0.0, 20.0),
        (f64::NAN, 20.0),
        (1.0, f64::INFINITY),
        (1.0, 1e5),
        (12.0, 20.0),
        (5.0, 5.0),
    ] {
        let e = CurveStudy::new(CurveKind::Grazing, range)
            .validate(&v)
            .unwrap_err();
        assert!(e.is_bad_input(), "{range:?}: {e}");
    }
}

#[test]
fn map_cells_follow_the_stability_of_the_equilibrium() {
    // On a 4 × 6 grid in (δ, q) around the Hopf curve, every cell classed "equilibrium" from
    // the far start has a stable equilibrium, and every cell whose equilibrium is unstable
    // oscillates (the far start cannot settle on an unstable equilibrium).
    let map = MapStudy {
        poppet_version: "test".into(),
        fixed: [("kappa", 1.25), ("beta", 20.0), ("r", 0.8)]
            .into_iter()
            .map(|(n, v)| (n.to_string(), v))
            .collect(),
        grid: Grid {
            first: Axis::new("delta", 6.0, 14.0, 4).unwrap(),
            second: Axis::new("q", 4.0, 14.0, 6).unwrap(),
        },
        window: WindowSettings::default(),
        tol: 1e-8,
        probe: true,
    };
    let cells = map.compute(&Quiet).unwrap();
    let mut both = (0, 0);
    for c in cells.into_iter().map(Option::unwrap) {
        let v = map.valve_at(c.index).unwrap();
        let y = equilibria::find(
            &v,
            &[v.equilibrium_lift(), 0.0, v.equilibrium_lift() + v.p.delta],
        )
        .unwrap();
        let stable = equilibria::analyse(&v, &y).stable;
        let class = c.class();
        if class == "equilibrium" {
            assert!(stable, "{:?}: equilibrium class but unstable", c.at);
            both.0 += 1;
        }
        if !stable {
            assert_ne!(class, "equilibrium", "{:?}", c.at);
            both.1 += 1;
        }
    }
    assert!(
        both.0 > 0 && both.1 > 0,
        "both sides of the Hopf curve: {both:?}"
    );
    // A grid naming no valve parameter is refused before any work.
    let bad = MapStudy {
        grid: Grid {
            first: Axis::new("zeta", 6.0, 14.0, 4).unwrap(),
            second: Axis::new("q", 4.0, 14.0, 6).unwrap(),
        },
        ..map
    };
    assert!(bad.validate().unwrap_err().is_bad_input());
}

#[test]
fn the_chatter_geometry_study_assembles_the_cells_it_would_compute_one_by_one() {
    use poppet::valve::geometry::basins::fate;
    use poppet::valve::studies::ChatterGeometryStudy;
    let v = valve(0.1, 20.0);
    let study = ChatterGeometryStudy {
        y2: Axis::new("y2", -1.0, -0.005, 7).unwrap(),
        y3: Some(Axis::new("y3", 10.0, 20.0, 5).unwrap()),
        preimages: 2,
        tol: 1e-10,
    };
    let g = study.compute(&v, &Quiet).unwrap();
    assert!(!g.interrupted);
    assert_eq!(g.cells.len(), 35);
    for (idx, c) in g.cells.iter().enumerate() {
        assert_eq!((c.i, c.j), (idx / 5, idx % 5), "grid order");
        assert_eq!(c.fate, fate(&v, c.y2, c.y3, 1e-10).unwrap());
    }
    assert_eq!(g.counts.values().sum::<usize>(), 35);
    assert!(g.preimages.iter().all(|p| p.k >= 1 && p.k <= 2) && !g.preimages.is_empty());
    // Stopped before it starts: marked, nothing computed.
    let s = study
        .compute(&v, &Deadline::at(std::time::Instant::now()))
        .unwrap();
    assert!(s.interrupted && s.cells.is_empty() && s.preimages.is_empty());
    // Refused before any work.
    for bad in [
        ChatterGeometryStudy {
            y2: Axis::new("y2", -1.0, 0.5, 3).unwrap(),
            ..study.clone()
        },
        ChatterGeometryStudy {
            preimages: 13,
            ..study.clone()
        },
        ChatterGeometryStudy {
            tol: 0.5,
            ..study.clone()
        },
    ] {
        assert!(bad.validate(&v).unwrap_err().is_bad_input());
    }
}

#[test]
fn diagram_part_names_are_their_json_names() {
    for p in [
        DiagramPart::Sweep,
        DiagramPart::Equilibrium,
        DiagramPart::SmoothCycle,
        DiagramPart::Impacting,
        DiagramPart::Doubled,
    ] {
        assert_eq!(serde_json::to_value(p).unwrap(), p.name());
    }
}

#[test]
fn the_located_points_move_less_than_their_tolerance_allows_between_two_tolerances() {
    // The paper's δ and a grid around it (the end of sticking 10 above), both sides of δ = 10.
    for delta in [7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0] {
        located_points_converge(delta);
    }
}

fn located_points_converge(delta: f64) {
    use poppet::valve::studies::{ConvergenceStudy, LocatedPoint};
    let c = ConvergenceStudy {
        delta,
        sticking_delta: delta + 10.0,
        ..ConvergenceStudy::default()
    }
    .compute(&valve(2.0, 10.0))
    .unwrap();
    assert_eq!(c.rows.len(), LocatedPoint::ALL.len());
    for r in &c.rows {
        assert_eq!(r.q.len(), 2);
        let spread = r
            .spread()
            .unwrap_or_else(|| panic!("{:?}: {:?}", r.point, r.q));
        // Integration at 1e-8 and 1e-10: a located flow moves by about 1e-8 relative, far
        // below the 1e-6 that a point located on the wrong branch or by a loose stop would.
        let q = *r.q[1].as_ref().unwrap();
        assert!(
            spread < 1e-6 * q.max(1.0),
            "δ = {delta}, {:?}: {:?}",
            r.point,
            r.q
        );
    }
    // The doublings straddle the orbit's start flow, the grazing lies above them.
    let at = |p| {
        *c.rows.iter().find(|r| r.point == p).unwrap().q[1]
            .as_ref()
            .unwrap()
    };
    assert!(at(LocatedPoint::PeriodDoublingBelow) < 2.0);
    assert!(at(LocatedPoint::PeriodDoublingAbove) > 2.0);
    assert!(at(LocatedPoint::HopfCycleGrazing) > at(LocatedPoint::PeriodDoublingAbove));
}

#[test]
fn the_convergence_study_checks_its_recipe() {
    use poppet::valve::studies::ConvergenceStudy;
    for bad in [
        ConvergenceStudy {
            tolerances: vec![],
            ..Default::default()
        },
        ConvergenceStudy {
            tolerances: vec![1e-2],
            ..Default::default()
        },
        ConvergenceStudy {
            delta: f64::NAN,
            ..Default::default()
        },
        ConvergenceStudy {
            orbit_q: -1.0,
            ..Default::default()
        },
    ] {
        assert!(bad.validate().is_err(), "{bad:?}");
    }
}

/// The period-doubling search up in q ends at its flow limit: at δ = 10 from the orbit at
/// q = 2, the doubling found with no limit (q_pd, a multiplier at −1 to 1e-9) is found again,
/// at −1 too, with any limit above it and with none below it, on both sides at relative
/// distances from 10⁻¹ to 10⁻⁷ (a doubling met within the step that reaches the limit is found
/// too: it was 2e-6 off, at −0.999993); an undamped valve (κ = 0), whose branch has no
/// doubling, ends at the limit instead of running on to q = 10⁴.
#[test]
fn a_period_doubling_search_ends_at_its_flow_limit_on_both_sides_of_the_doubling() {
    use poppet::cont::Watch;
    use poppet::orbits::attracting_orbit;
    use poppet::valve::studies::curve::{period_doubling_search, MAX_DELTA};
    use poppet::valve::studies::Towards;
    let o = poppet::sim::SimOptions::default();
    let search = |v: &Valve, q_max: f64| {
        let orb = attracting_orbit(v, v.default_start(), &o, &WindowSettings::default()).unwrap();
        period_doubling_search(v, &orb, Towards::Up, q_max, &o, &Watch::default())
            .and_then(|s| s.found())
    };
    let v = valve(2.0, 10.0);
    // A doubling is where a multiplier of the section map passes through −1.
    let at_minus_one = |p: &OrbitPoint| {
        p.multipliers
            .iter()
            .any(|m| (m[0] + 1.0).abs() <= 1e-9 && m[1].abs() <= 1e-9)
    };
    let free = search(&v, MAX_DELTA).unwrap().1;
    let q_pd = free.param;
    assert!(q_pd > 2.0 && q_pd < 10.0, "{q_pd}");
    assert!(at_minus_one(&free), "{:?}", free.multipliers);
    for k in 1..=7 {
        let d = 10f64.powi(-k);
        let above = search(&v, q_pd * (1.0 + d)).unwrap_or_else(|e| panic!("+{d:e}: {e}"));
        assert!(at_minus_one(&above.1), "+{d:e}: {:?}", above.1.multipliers);
        assert!(
            (above.1.param - q_pd).abs() <= 1e-9 * q_pd,
            "+{d:e}: {} vs {q_pd}",
            above.1.param
        );
        let below = search(&v, q_pd * (1.0 - d)).unwrap_err().to_string();
        assert!(
            below.contains("no period doubling")
                && below.contains(&format!("{}", q_pd * (1.0 - d))),
            "-{d:e}: {below}"
        );
    }
    let e = search(&undamped(0.65), 24.0).unwrap_err().to_string();
    assert!(e.contains("to q = 24"), "{e}");
}

/// A branch searched without a doubling settles the starts on it: the undamped valve's
/// period-1 branch searched down from q = 0.65 holds the attracting orbits computed afresh at
/// 20 flows along it, and not the same points moved by 5% of their size, nor flows beyond it.
#[test]
fn orbits_on_a_searched_branch_are_recognised_and_others_are_not() {
    use poppet::cont::Watch;
    use poppet::orbits::attracting_orbit;
    use poppet::valve::studies::curve::{on_branch, period_doubling_search, PdSearch};
    use poppet::valve::studies::Towards;
    let o = poppet::sim::SimOptions::default();
    let v = undamped(0.65);
    let orb = attracting_orbit(&v, v.default_start(), &o, &WindowSettings::default()).unwrap();
    let Ok(PdSearch::NotFound { points, .. }) =
        period_doubling_search(&v, &orb, Towards::Down, 24.0, &o, &Watch::default())
    else {
        panic!("a doubling down the undamped branch");
    };
    let lo = points.iter().map(|p| p.param).fold(f64::INFINITY, f64::min);
    assert!(lo < 2e-3, "{lo}");
    let mut checked = 0;
    for i in 0..20 {
        let q = 0.01 + 0.6 * i as f64 / 19.0;
        let m = undamped(q);
        let Ok(orb) = attracting_orbit(&m, m.default_start(), &o, &WindowSettings::default())
        else {
            continue;
        };
        if orb.impacts_per_period != 1 || orb.sticks {
            continue;
        }
        assert!(on_branch(&points, q, &orb.point), "q {q}: {:?}", orb.point);
        let size = 1.0 + orb.point.iter().map(|v| v.abs()).fold(0.0, f64::max);
        for k in 0..3 {
            let mut off = orb.point.clone();
            off[k] += 0.05 * size;
            assert!(!on_branch(&points, q, &off), "q {q}: moved {k}");
        }
        assert!(
            !on_branch(&points, 0.7, &orb.point) || q > 0.6,
            "q {q} at 0.7"
        );
        checked += 1;
    }
    assert!(checked >= 15, "{checked}");
}
