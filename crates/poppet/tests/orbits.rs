//! Periodic orbits through impacts: map Jacobians against finite differences of the simulator,
//! multipliers against the monodromy of the full flow, the trivial multiplier, and periods
//! against separate simulations.

mod common;

use nalgebra::DMatrix;
use poppet::cont::Special;
use poppet::flow::{integrate, StepperOptions};
use poppet::model::VectorField;
use poppet::orbits::maps::flow_jacobian;
use poppet::orbits::{attracting_orbit, fixed_point, map, Section};
use poppet::sim::{Event, Recorder, SimOptions, Simulator};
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
    SimOptions::at_tolerance(1e-12)
}

/// The tolerance and steps that `poppet continue` uses for branches.
fn branch_opts() -> SimOptions {
    SimOptions::at_tolerance(1e-10)
}

fn branch_settings() -> poppet::cont::Settings {
    poppet::cont::Settings {
        step: 0.02,
        max_step: 0.2,
        ..poppet::cont::Settings::default()
    }
}

fn max_rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / (1.0 + a.amax())
}

/// Central differences of a section map in the section's free coordinates.
fn fd_jacobian(v: &Valve, section: Section, y: &[f64; 3], free: &[usize]) -> DMatrix<f64> {
    let mut j = DMatrix::zeros(3, 3);
    for &c in free {
        let h = 1e-6 * (1.0 + y[c].abs());
        let (mut yp, mut ym) = (*y, *y);
        yp[c] += h;
        ym[c] -= h;
        let (p, m) = (
            map(v, section, &yp, &opts()).unwrap(),
            map(v, section, &ym, &opts()).unwrap(),
        );
        for r in 0..3 {
            j[(r, c)] = (p.next[r] - m.next[r]) / (2.0 * h);
        }
    }
    j
}

#[test]
fn impact_map_jacobian_matches_finite_differences_across_impacts() {
    let v = valve(2.0, 10.0);
    let orbit =
        attracting_orbit(&v, [0.1, 0.0, 10.0], &opts(), &WindowSettings::default()).unwrap();
    assert_eq!(orbit.section, Section::Impact);
    // A point near (not on) the orbit.
    let y = [0.0, orbit.point[1] * 1.01, orbit.point[2] + 0.01];
    let s = map(&v, Section::Impact, &y, &opts()).unwrap();
    let fd = fd_jacobian(&v, Section::Impact, &y, &[1, 2]);
    let mut an = s.jacobian.clone();
    an.set_column(0, &nalgebra::DVector::zeros(3));
    assert!(
        max_rel(&an, &fd) < 1e-5,
        "analytic\n{an}\nfinite differences\n{fd}"
    );
}

#[test]
fn maximum_map_jacobian_matches_finite_differences() {
    let v = valve(8.25, 10.0);
    let orbit =
        attracting_orbit(&v, [0.1, 0.0, 10.0], &opts(), &WindowSettings::default()).unwrap();
    assert_eq!(orbit.section, Section::Maximum);
    let y = [orbit.point[0] * 1.01, 0.0, orbit.point[2] - 0.01];
    let s = map(&v, Section::Maximum, &y, &opts()).unwrap();
    let fd = fd_jacobian(&v, Section::Maximum, &y, &[0, 2]);
    let mut an = s.jacobian.clone();
    an.set_column(1, &nalgebra::DVector::zeros(3));
    assert!(
        max_rel(&an, &fd) < 1e-5,
        "analytic\n{an}\nfinite differences\n{fd}"
    );
}

#[test]
fn non_impacting_cycle_multipliers_match_the_monodromy_of_the_flow() {
    let v = valve(8.25, 10.0);
    let orbit =
        attracting_orbit(&v, [0.1, 0.0, 10.0], &opts(), &WindowSettings::default()).unwrap();
    let y0 = [orbit.point[0], orbit.point[1], orbit.point[2]];
    let t = orbit.period;
    // Trivial multiplier from the variational equations over one period: 1 to 1e-8.
    let (end, phi) = flow_jacobian(&v, &y0, t, 1e-13).unwrap();
    assert!(
        (end[0] - y0[0]).abs() < 1e-9 && (end[2] - y0[2]).abs() < 1e-9,
        "{end:?} vs {y0:?}"
    );
    let ev = poppet::equilibria::spectrum::eigenvalues(&phi);
    let trivial = ev
        .iter()
        .map(|l| (l - nalgebra::Complex::new(1.0, 0.0)).norm())
        .fold(f64::INFINITY, f64::min);
    assert!(
        trivial < 1e-8,
        "trivial multiplier off by {trivial:e}: {ev:?}"
    );
    // The monodromy by finite differences of the full flow has the orbit's multipliers.
    let f = |y: &[f64; 3]| Some(v.rhs(y));
    let so = StepperOptions {
        rtol: 1e-13,
        atol: 1e-13,
        ..StepperOptions::default()
    };
    let mut m = DMatrix::zeros(3, 3);
    for c in 0..3 {
        let h = 1e-6;
        let (mut yp, mut ym) = (y0, y0);
        yp[c] += h;
        ym[c] -= h;
        let (a, _) = integrate(&f, 0.0, yp, t, so).unwrap();
        let (b, _) = integrate(&f, 0.0, ym, t, so).unwrap();
        for r in 0..3 {
            m[(r, c)] = (a[r] - b[r]) / (2.0 * h);
        }
    }
    let fd_ev = poppet::equilibria::spectrum::eigenvalues(&m);
    for mu in &orbit.multipliers[1..] {
        let z = nalgebra::Complex::new(mu[0], mu[1]);
        let close = fd_ev
            .iter()
            .map(|l| (l - z).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(close < 1e-5, "multiplier {z} not among {fd_ev:?}");
    }
    assert!(orbit.stable);
}

#[test]
fn period_one_impacting_orbit_is_a_fixed_point_with_the_simulated_period() {
    let v = valve(2.0, 10.0);
    let orbit =
        attracting_orbit(&v, [0.1, 0.0, 10.0], &opts(), &WindowSettings::default()).unwrap();
    assert_eq!(orbit.impacts_per_period, 1);
    let y = [0.0, orbit.point[1], orbit.point[2]];
    let s = map(&v, Section::Impact, &y, &opts()).unwrap();
    assert!((s.next[1] - y[1]).abs() < 1e-9 && (s.next[2] - y[2]).abs() < 1e-9);
    // Independent: the interval between impacts of a long simulation from the fixed point.
    let mut rec = Recorder::default();
    Simulator::new(&v, opts())
        .unwrap()
        .run(0.0, y, 20.0, &mut rec)
        .unwrap();
    let t: Vec<f64> = rec
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Impact { t, .. } => Some(*t),
            _ => None,
        })
        .collect();
    for pair in t.windows(2) {
        assert!((pair[1] - pair[0] - orbit.period).abs() < 1e-8);
    }
    // It attracts: the simulation found it; the multipliers agree.
    assert!(orbit.stable, "{:?}", orbit.multipliers);
    // Newton from a perturbed start returns to it.
    let again = fixed_point(
        &v,
        Section::Impact,
        &[0.0, y[1] * 1.05, y[2] * 0.99],
        1,
        &opts(),
    )
    .unwrap();
    assert!((again.point[1] - y[1]).abs() < 1e-9 && (again.point[2] - y[2]).abs() < 1e-9);
}

#[test]
fn chattering_orbit_with_sticking() {
    let v = valve(0.1, 20.0);
    let orbit =
        attracting_orbit(&v, [0.1, 0.0, 20.0], &opts(), &WindowSettings::default()).unwrap();
    assert!(orbit.sticks);
    // Independent: release-to-release interval of a simulation.
    let mut rec = Recorder::default();
    Simulator::new(&v, opts())
        .unwrap()
        .run(0.0, [0.0, 0.0, 20.0], 20.0, &mut rec)
        .unwrap();
    let r: Vec<f64> = rec
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Release { t, .. } => Some(*t),
            _ => None,
        })
        .collect();
    assert!(
        (r[1] - r[0] - orbit.period).abs() < 1e-8,
        "{} vs {}",
        r[1] - r[0],
        orbit.period
    );
    // All such orbits leave from the release point: the section map is constant.
    assert!(orbit.multipliers[1..]
        .iter()
        .all(|m| m[0] == 0.0 && m[1] == 0.0));
}

#[test]
fn hopf_cycle_is_continued_to_its_grazing_point() {
    use poppet::cont::Settings;
    use poppet::equilibria::hopf::hopf_points;
    use poppet::orbits::from_hopf::hopf_seed;
    use poppet::orbits::{continue_orbit, OrbitKind};
    let v = valve(0.05, 10.0);
    let (hs, _) = hopf_points(&v, "q", 50.0, None, &Settings::default()).unwrap();
    let h = &hs[0];
    let qh = h.param("q");
    let seed = hopf_seed(&v, h, "q", &opts()).unwrap();
    let (m1, y) = (seed.model, seed.state);
    // A cycle to the corrector's tolerance: Newton stops once its step is below 100 rtol, and
    // the seed's return gap on the section of maxima is then within ‖DP − I‖ + 1 times that.
    let step = map(&m1, Section::Maximum, &y, &opts()).unwrap();
    let (gap, norm) = common::return_gap(&step, &y);
    let size = 1.0 + y.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    assert!(
        gap <= (norm + 1.0) * 100.0 * 1e-12 * size,
        "the seed returns {gap:e} away (‖DP − I‖ {norm})"
    );
    assert!(
        m1.p.q < qh,
        "supercritical at δ = 10: the cycle is below the Hopf point"
    );
    let settings = Settings {
        step: 0.01,
        max_step: 0.05,
        ..Settings::default()
    };
    let branch = continue_orbit(&m1, OrbitKind::Smooth, &y, "q", 0.5, &opts(), &settings).unwrap();
    let graze = branch
        .iter()
        .find(|p| p.label == Some(Special::Grazing))
        .expect("a grazing point");
    // The cycle there touches the seat: minimum lift 0, at a minimum (zero velocity).
    assert!(
        graze.min_position.abs() < 1e-8,
        "min y1 = {:e}",
        graze.min_position
    );
    assert!(graze.param < qh && graze.param > 0.5);
    // Independent: the cycle on the branch at q = 8.25 is the one simulation finds there.
    let sim = attracting_orbit(
        &valve(8.25, 10.0),
        [0.1, 0.0, 10.0],
        &opts(),
        &WindowSettings::default(),
    )
    .unwrap();
    let near = branch
        .windows(2)
        .find(|w| (w[0].param - 8.25) * (w[1].param - 8.25) <= 0.0)
        .expect("the branch passes q = 8.25");
    let s = (8.25 - near[0].param) / (near[1].param - near[0].param);
    let period = near[0].period + s * (near[1].period - near[0].period);
    assert!(
        (period - sim.period).abs() < 1e-3 * sim.period,
        "{period} vs {}",
        sim.period
    );
    // Stable along the way (supercritical Hopf) until it grazes.
    assert!(branch
        .iter()
        .filter(|p| p.label.is_none())
        .all(|p| p.stable));
}

#[test]
fn period_doubling_on_the_impacting_branch_matches_simulation_on_both_sides() {
    use poppet::cont::Settings;
    use poppet::orbits::{continue_orbit, OrbitKind};
    use poppet::sweep::{attractor, Class};
    let v = valve(2.0, 10.0);
    let orbit =
        attracting_orbit(&v, [0.1, 0.0, 10.0], &opts(), &WindowSettings::default()).unwrap();
    let y = [orbit.point[0], orbit.point[1], orbit.point[2]];
    let settings = Settings {
        step: 0.02,
        max_step: 0.2,
        stop_at: vec![Special::PeriodDoubling],
        ..Settings::default()
    };
    // Downwards: the lower doubling (q ≈ 1.37) is supercritical, towards the period-doubling
    // cascade at smaller flow.
    let branch = continue_orbit(
        &v,
        OrbitKind::Impacting(1),
        &y,
        "q",
        0.5,
        &opts(),
        &settings,
    )
    .unwrap();
    let pd = branch.last().unwrap();
    assert_eq!(pd.label, Some(Special::PeriodDoubling));
    // A multiplier is -1 there.
    let closest = pd
        .multipliers
        .iter()
        .map(|m| ((m[0] + 1.0).powi(2) + m[1].powi(2)).sqrt())
        .fold(f64::INFINITY, f64::min);
    assert!(closest < 1e-8, "{:?}", pd.multipliers);
    // Independent: simulation started on this orbit (other orbits coexist, so start at the
    // doubling's own state) settles on period 1 on the branch's side and on the doubled orbit,
    // with two impacts and about twice the period, past it.
    let w = WindowSettings::default();
    let start = [pd.state[0], pd.state[1], pd.state[2]];
    let before = attractor(&valve(pd.param + 0.03, 10.0), start, &opts(), &w).unwrap();
    let past = attractor(&valve(pd.param - 0.03, 10.0), start, &opts(), &w).unwrap();
    assert_eq!(before.class, Class::ImpactingPeriodic(1));
    assert!((before.period.unwrap() - pd.period).abs() < 0.05 * pd.period);
    assert_eq!(past.class, Class::ImpactingPeriodic(2), "{:?}", past.period);
    assert!((past.period.unwrap() - 2.0 * pd.period).abs() < 0.05 * pd.period);
    // The stable part of the branch ends at the doubling.
    assert!(branch[..branch.len() - 1].iter().all(|p| p.stable));
    // Branch switch: the doubled orbit found next to the doubling is the period-2 orbit that
    // simulation settles on there.
    use poppet::orbits::branch::switch_at_period_doubling;
    let (m2, y2) = switch_at_period_doubling(&v, pd, 1, "q", 0.02, &opts()).unwrap();
    assert!(
        m2.p.q < pd.param,
        "the doubled orbit lies on the small-flow side"
    );
    let sim = attracting_orbit(&m2, start, &opts(), &w).unwrap();
    assert_eq!(sim.impacts_per_period, 2);
    let doubled = fixed_point(&m2, Section::Impact, &y2, 2, &opts()).unwrap();
    assert!(
        (doubled.period - sim.period).abs() < 1e-8 * sim.period,
        "{} vs {}",
        doubled.period,
        sim.period
    );
    assert!(doubled.stable);
    // Its points are the simulated orbit's impacts (one of the two).
    let d1 = (doubled.point[1] - sim.point[1]).abs() + (doubled.point[2] - sim.point[2]).abs();
    let after = map(
        &m2,
        Section::Impact,
        &[0.0, doubled.point[1], doubled.point[2]],
        &opts(),
    )
    .unwrap();
    let d2 = (after.next[1] - sim.point[1]).abs() + (after.next[2] - sim.point[2]).abs();
    assert!(d1.min(d2) < 1e-7, "{d1:e} {d2:e}");
}

#[test]
fn the_chattering_orbit_from_simulation_is_the_one_continuation_returns() {
    use poppet::orbits::sticking::continue_sticking;
    let v = valve(0.1, 20.0);
    let sim = attracting_orbit(&v, [0.1, 0.0, 20.0], &opts(), &WindowSettings::default()).unwrap();
    assert!(sim.sticks);
    let release = |m: &Valve| [0.0, 0.0, m.p.delta];
    let branch = continue_sticking(&v, "q", 3.0, 30, &release, &opts(), 500.0).unwrap();
    // Same orbit at the start: the periods agree.
    assert!(
        (branch[0].period - sim.period).abs() < 1e-8 * sim.period,
        "{} vs {}",
        branch[0].period,
        sim.period
    );
    // The stay on the seat per cycle: from the accumulation at y3 below δ up to release.
    assert!(branch.iter().all(|o| o.stuck_time > 0.0));
    // On a finer grid (0.1 to 0.12 in 20 steps) the branch walks every grid point below
    // the onset, then bisects to the same onset as on the coarse grid.
    let fine = continue_sticking(&v, "q", 0.12, 20, &release, &opts(), 500.0).unwrap();
    let (coarse_end, fine_end) = (branch.last().unwrap().param, fine.last().unwrap().param);
    assert!(
        (coarse_end - fine_end).abs() <= 1e-8 * coarse_end,
        "onset at {coarse_end} and {fine_end}"
    );
    let grid: Vec<f64> = (1..=20)
        .map(|i| 0.1 + 0.02 * i as f64 / 20.0)
        .filter(|g| *g < fine_end)
        .collect();
    let walked: Vec<f64> = fine[1..fine.len() - 1].iter().map(|o| o.param).collect();
    assert!(grid.len() >= 5, "{grid:?}");
    assert_eq!(
        walked.len(),
        grid.len(),
        "{walked:?} below the onset at {fine_end}"
    );
    for (w, g) in walked.iter().zip(&grid) {
        assert!((w - g).abs() <= 1e-12, "{w} off the grid point {g}");
    }
    // Sticking ends somewhere in (0.1, 3]: located; just past it the cycle from release has
    // no sticking (independent run of the simulator).
    let end = branch.last().unwrap();
    assert_eq!(
        end.label,
        Some(Special::StickingOnset),
        "{:?}",
        branch.iter().map(|o| o.param).collect::<Vec<_>>()
    );
    let past = valve(end.param * (1.0 + 1e-6), 20.0);
    let mut rec = Recorder::default();
    Simulator::new(&past, opts())
        .unwrap()
        .run(0.0, [0.0, 0.0, 20.0], 500.0, &mut rec)
        .unwrap();
    assert!(
        rec.of_kind("stick").is_empty(),
        "still sticks past the located end"
    );
    assert!(end.stuck_time < branch[0].stuck_time);
}

/// The period-1 impacting orbit, continued up in q, ends where its impact speed vanishes: at
/// the grazing of the smooth cycle. Two independent computations of one point: the smooth
/// branch located by its minimum-lift event, the impacting branch by the approach in the
/// impact speed with Richardson extrapolation.
#[test]
fn the_impacting_branch_ends_at_the_grazing_of_the_smooth_cycle() {
    use poppet::orbits::branch::cycle_from_hopf;
    use poppet::orbits::{continue_orbit, OrbitKind};
    let o = branch_opts();
    let settings = branch_settings();
    let (m1, y, _) = cycle_from_hopf(&valve(1e-3, 10.0), "q", 1e3, &o).unwrap();
    let smooth = continue_orbit(&m1, OrbitKind::Smooth, &y, "q", 7.0, &o, &settings).unwrap();
    let q_smooth = smooth
        .iter()
        .find(|p| p.label == Some(Special::Grazing))
        .expect("the smooth cycle grazes")
        .param;
    let v = valve(2.0, 10.0);
    let orb = attracting_orbit(&v, [0.1, 0.0, 10.0], &o, &WindowSettings::default()).unwrap();
    assert_eq!(orb.impacts_per_period, 1);
    let y0 = [orb.point[0], orb.point[1], orb.point[2]];
    let up = continue_orbit(&v, OrbitKind::Impacting(1), &y0, "q", 10.0, &o, &settings).unwrap();
    let end = up.last().unwrap();
    assert_eq!(end.label, Some(Special::Grazing));
    assert!(
        (end.param - q_smooth).abs() < 1e-5,
        "impacting branch grazes at {} and the smooth cycle at {q_smooth}",
        end.param
    );
    assert_eq!(end.amplitude, 0.0);
    // On the way in, the impact speed falls steadily and the period stays that of the cycle.
    let tail = &up[up.len().saturating_sub(6)..];
    assert!(tail.windows(2).all(|w| w[1].amplitude < w[0].amplitude));
    let p_smooth = smooth.last().unwrap().period;
    assert!(
        (end.period - p_smooth).abs() < 1e-2 * p_smooth,
        "{} vs {p_smooth}",
        end.period
    );
}

/// Continued on the impacting side from the smooth cycle's grazing point, the impacting orbit
/// is the period-1 branch found from simulation at q = 2: the same period doublings.
#[test]
fn the_impacting_branch_born_at_grazing_is_the_one_from_simulation() {
    use poppet::orbits::branch::{cycle_from_hopf, impacting_from_grazing};
    use poppet::orbits::{continue_orbit, OrbitKind};
    let o = branch_opts();
    let settings = branch_settings();
    let (m1, y, _) = cycle_from_hopf(&valve(1e-3, 10.0), "q", 1e3, &o).unwrap();
    let smooth = continue_orbit(&m1, OrbitKind::Smooth, &y, "q", 7.0, &o, &settings).unwrap();
    let g = smooth
        .iter()
        .find(|p| p.label == Some(Special::Grazing))
        .unwrap();
    let born = impacting_from_grazing(&valve(2.0, 10.0), g, "q", 1.0, &o, &settings).unwrap();
    assert_eq!(born[0].label, Some(Special::Grazing));
    let pds = |b: &[poppet::orbits::OrbitPoint]| -> Vec<f64> {
        b.iter()
            .filter(|p| p.label == Some(Special::PeriodDoubling))
            .map(|p| p.param)
            .collect()
    };
    let from_grazing = pds(&born);
    let v = valve(2.0, 10.0);
    let orb = attracting_orbit(&v, [0.1, 0.0, 10.0], &o, &WindowSettings::default()).unwrap();
    let y0 = [orb.point[0], orb.point[1], orb.point[2]];
    let mut from_sim =
        pds(&continue_orbit(&v, OrbitKind::Impacting(1), &y0, "q", 10.0, &o, &settings).unwrap());
    from_sim.extend(pds(&continue_orbit(
        &v,
        OrbitKind::Impacting(1),
        &y0,
        "q",
        1.0,
        &o,
        &settings,
    )
    .unwrap()));
    assert_eq!(from_grazing.len(), 2, "{from_grazing:?}");
    for q in &from_grazing {
        assert!(
            from_sim.iter().any(|p| (p - q).abs() < 1e-6),
            "period doubling at {q} from grazing, {from_sim:?} from simulation"
        );
    }
}

/// The sticking-onset curve: at each of its points, simulation sticks just below it in q and
/// no longer sticks just above.
#[test]
fn the_sticking_onset_curve_bounds_chatter_with_sticking() {
    use poppet::orbits::sticking::sticking_onset_curve;
    use poppet::sweep::attractor;
    let o = branch_opts();
    let release = |m: &Valve| [0.0, 0.0, m.p.delta];
    let c = sticking_onset_curve(
        &valve(0.05, 20.0),
        "q",
        "delta",
        &[15.0, 20.0, 30.0],
        &|d| vec![0.0025 * d, 0.001 * d],
        &|d| 0.05 * d,
        &release,
        &o,
    )
    .unwrap();
    assert_eq!(c.len(), 3, "{c:?}");
    // δ = 20 and 30: the one-parameter ends found by `poppet continue` (q ≈ 0.10911, 0.22449).
    assert!((c[1].0 - 0.10911).abs() < 1e-4, "{c:?}");
    assert!((c[2].0 - 0.22449).abs() < 1e-4, "{c:?}");
    for (q, d) in c {
        let w = WindowSettings::default();
        let below = attractor(&valve(q * 0.99, d), [0.0, 0.0, d], &o, &w).unwrap();
        let above = attractor(&valve(q * 1.01, d), [0.0, 0.0, d], &o, &w).unwrap();
        assert!(below.sticks > 0, "δ = {d}: no sticking just below q = {q}");
        assert_eq!(above.sticks, 0, "δ = {d}: sticking just above q = {q}");
    }
}

/// An impacting branch stays inside the range it is given: its grazing approach (at fixed
/// impact speeds) must not carry it past the range's end. Down from q = 2 the impact speed
/// falls to zero only as q → 0 (the valve shuts), so every lower end above 0 is a boundary;
/// up, the branch grazes at q ≈ 7.557 (δ = 10) and ends there only when the range holds it.
#[test]
fn an_impacting_branch_ends_at_its_range_or_at_a_grazing_inside_it() {
    use poppet::orbits::{continue_orbit, OrbitKind};
    let o = branch_opts();
    let settings = branch_settings();
    let v = valve(2.0, 10.0);
    let orb = attracting_orbit(&v, [0.1, 0.0, 10.0], &o, &WindowSettings::default()).unwrap();
    let y0 = [orb.point[0], orb.point[1], orb.point[2]];
    for lo in [0.02, 0.05, 0.1, 0.2, 0.5] {
        let b = continue_orbit(&v, OrbitKind::Impacting(1), &y0, "q", lo, &o, &settings).unwrap();
        assert!(
            b.iter().all(|p| p.param >= lo),
            "down to {lo}: a point below"
        );
        assert_eq!(
            b.last().unwrap().label,
            Some(Special::Boundary),
            "down to {lo}"
        );
        assert!(
            b.iter().all(|p| p.label != Some(Special::Grazing)),
            "down to {lo}"
        );
    }
    for (hi, grazes) in [(7.0, false), (7.5, false), (7.6, true), (8.0, true)] {
        let b = continue_orbit(&v, OrbitKind::Impacting(1), &y0, "q", hi, &o, &settings).unwrap();
        let end = b.last().unwrap();
        assert!(b.iter().all(|p| p.param <= hi), "up to {hi}: a point above");
        if grazes {
            assert_eq!(end.label, Some(Special::Grazing), "up to {hi}");
            assert!(
                (end.param - 7.5572).abs() < 1e-3,
                "up to {hi}: {}",
                end.param
            );
        } else {
            assert_eq!(end.label, Some(Special::Boundary), "up to {hi}");
        }
    }
}

#[test]
fn the_unknowns_of_orbit_and_curve_problems_are_named() {
    use poppet::cont::ZeroProblem;
    use poppet::orbits::curves::{Condition, CurveProblem};
    use poppet::orbits::{OrbitKind, OrbitProblem};
    // On the impact section the lift is fixed (y1 = 0), on the section of maxima the
    // velocity (y2 = 0): the others are unknowns, then the parameter(s).
    let v = valve(2.0, 10.0);
    let impacting = OrbitProblem::new(&v, OrbitKind::Impacting(1), "q", opts()).unwrap();
    assert_eq!(impacting.unknown_names(), ["y2", "y3", "q"]);
    let smooth = OrbitProblem::new(&v, OrbitKind::Smooth, "delta", opts()).unwrap();
    assert_eq!(smooth.unknown_names(), ["y1", "y3", "delta"]);
    let curve = CurveProblem::new(
        &v,
        OrbitKind::Smooth,
        Condition::Grazing,
        "q",
        "delta",
        opts(),
    )
    .unwrap();
    assert_eq!(curve.unknown_names(), ["x0", "x1", "q", "delta"]);
}

#[test]
fn the_impact_map_refuses_a_state_off_its_section() {
    // Just before an impact means on the seat (y1 = 0) moving into it (y2 < 0).
    let v = valve(2.0, 10.0);
    assert!(map(&v, Section::Impact, &[0.0, -0.5, 9.0], &opts()).is_ok());
    for y in [
        [1e-3, -0.5, 9.0],
        [0.0, 0.5, 9.0],
        [0.0, 0.0, 9.0],
        [0.2, 0.5, 9.0],
    ] {
        let err = map(&v, Section::Impact, &y, &opts()).unwrap_err();
        assert!(
            err.to_string()
                .contains("not a state just before an impact"),
            "{y:?}: {err}"
        );
    }
}

#[test]
fn the_hopf_seed_is_a_cycle_over_a_grid_of_preloads() {
    use poppet::cont::Settings;
    use poppet::equilibria::hopf::hopf_points;
    use poppet::orbits::from_hopf::hopf_seed;
    // 40 preloads from 0.5 to 80, on both sides of the Bautin point (δ ≈ 30.3): the seed
    // returns to itself on the section of maxima within what Newton's tolerance allows, with
    // the period of the Hopf point's frequency within 25%.
    for k in 0..40 {
        let delta = 0.5 * 160f64.powf(k as f64 / 39.0);
        let v = valve(0.05, delta);
        let (hs, _) = hopf_points(&v, "q", 1e3, None, &Settings::default()).unwrap();
        let seed = hopf_seed(&v, &hs[0], "q", &opts()).unwrap();
        let step = map(&seed.model, Section::Maximum, &seed.state, &opts()).unwrap();
        let (gap, norm) = common::return_gap(&step, &seed.state);
        let size = 1.0 + seed.state.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        assert!(
            gap <= (norm + 1.0) * 100.0 * 1e-12 * size,
            "δ = {delta}: the seed returns {gap:e} away (‖DP − I‖ {norm})"
        );
        let period = 2.0 * std::f64::consts::PI / hs[0].omega;
        assert!((step.time - period).abs() <= 0.25 * period, "δ = {delta}");
    }
}
