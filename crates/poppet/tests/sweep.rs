//! Brute-force classification checked against independent criteria (eigenvalues of the
//! closed-form equilibrium, periods read off separate simulations), hysteresis between up and
//! down sweeps, and grids and shards.

use poppet::equilibria::analyse;
use poppet::sim::{Event, Recorder, SimOptions, Simulator};
use poppet::sweep::{attractor, sweep, Axis, Class, Direction, Grid, Shard, WindowSettings};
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
    SimOptions::at_tolerance(1e-10)
}

/// Events of a plain run from `y0` over [0, t_end] (the independent record).
fn events(v: &Valve, y0: [f64; 3], t_end: f64) -> Vec<Event<3>> {
    let mut rec = Recorder::default();
    Simulator::new(v, opts())
        .unwrap()
        .run(0.0, y0, t_end, &mut rec)
        .unwrap();
    rec.events
}

#[test]
fn stable_equilibrium_at_large_flow() {
    let v = valve(20.0, 10.0);
    let a = attractor(&v, [0.1, 0.0, 10.0], &opts(), &WindowSettings::default()).unwrap();
    assert_eq!(a.class, Class::Equilibrium);
    // Independent: the closed-form equilibrium is linearly stable, and the run ends on it.
    let y1 = v.equilibrium_lift();
    let e = analyse(&v, &[y1, 0.0, y1 + 10.0]);
    assert!(e.stable, "{:?}", e.eigenvalues);
    assert!((a.y_end[0] - y1).abs() < 1e-6 && (a.y_end[2] - y1 - 10.0).abs() < 1e-6);
}

#[test]
fn non_impacting_cycle_just_below_the_hopf_point() {
    // The Hopf point at δ = 10 is at q ≈ 8.491 (supercritical).
    let v = valve(8.25, 10.0);
    let w = WindowSettings::default();
    let a = attractor(&v, [0.1, 0.0, 10.0], &opts(), &w).unwrap();
    assert_eq!(a.class, Class::Periodic);
    assert_eq!(a.impacts, 0);
    // Independent: the equilibrium is unstable here, and the period is the spacing of the
    // maxima of the lift in a separate run.
    let y1 = v.equilibrium_lift();
    assert!(!analyse(&v, &[y1, 0.0, y1 + 10.0]).stable);
    let maxima: Vec<f64> = events(&v, [0.1, 0.0, 10.0], w.transient + w.window)
        .iter()
        .filter_map(|e| match e {
            Event::Maximum { t, .. } if *t > w.transient => Some(*t),
            _ => None,
        })
        .collect();
    let spacing = (maxima[maxima.len() - 1] - maxima[0]) / (maxima.len() - 1) as f64;
    let p = a.period.unwrap();
    assert!(
        (p - spacing).abs() < 1e-4 * p,
        "period {p} vs maxima spacing {spacing}"
    );
}

#[test]
fn period_one_impacting_orbit_at_moderate_flow() {
    let v = valve(2.0, 10.0);
    let w = WindowSettings::default();
    let a = attractor(&v, [0.1, 0.0, 10.0], &opts(), &w).unwrap();
    assert_eq!(a.class, Class::ImpactingPeriodic(1));
    // Independent: consecutive impact times of a separate run are equally spaced by the period.
    let times: Vec<f64> = events(&v, [0.1, 0.0, 10.0], w.transient + w.window)
        .iter()
        .filter_map(|e| match e {
            Event::Impact { t, .. } if *t > w.transient => Some(*t),
            _ => None,
        })
        .collect();
    let p = a.period.unwrap();
    for pair in times.windows(2) {
        assert!(
            (pair[1] - pair[0] - p).abs() < 1e-6 * p,
            "interval {} vs period {p}",
            pair[1] - pair[0]
        );
    }
}

#[test]
fn complete_chatter_with_sticking_at_very_small_flow() {
    let v = valve(0.1, 20.0);
    let w = WindowSettings::default();
    let a = attractor(&v, [0.1, 0.0, 20.0], &opts(), &w).unwrap();
    assert_eq!(a.class, Class::ChatterSticking);
    // Independent: every cycle leaves from the release point, so release-to-release intervals
    // of a separate run are all equal to the period; each stick lasts (δ − y3)/(βq).
    let ev = events(&v, [0.1, 0.0, 20.0], w.transient + w.window);
    let releases: Vec<f64> = ev
        .iter()
        .filter_map(|e| match e {
            Event::Release { t, .. } => Some(*t),
            _ => None,
        })
        .collect();
    let p = a.period.unwrap();
    for pair in releases[1..].windows(2) {
        assert!((pair[1] - pair[0] - p).abs() < 1e-8 * p);
    }
    let mut last_stick = None;
    for e in &ev {
        match *e {
            Event::Stick { t, y, .. } => last_stick = Some((t, y[2])),
            Event::Release { t, .. } => {
                if let Some((ts, y3)) = last_stick.take() {
                    assert!(((t - ts) - (20.0 - y3) / (20.0 * 0.1)).abs() < 1e-10);
                }
            }
            _ => {}
        }
    }
}

#[test]
fn up_and_down_sweeps_differ_where_an_oscillation_coexists_with_a_stable_equilibrium() {
    // δ = 40 is above the Bautin point: the Hopf point (q ≈ 45.8) is subcritical, and a large
    // impacting oscillation persists on the linearly stable side.
    let axis = Axis::new("q", 44.0, 48.0, 5).unwrap();
    let start = valve(44.0, 40.0);
    let w = WindowSettings::default();
    let mut results = Vec::new();
    for d in [Direction::Up, Direction::Down] {
        sweep(&start, &axis, d, [0.1, 0.0, 40.0], &opts(), &w, &mut |p| {
            results.push((
                p.value,
                d,
                p.attractor.class,
                p.attractor.max_impact_velocity,
            ))
        })
        .unwrap();
    }
    let mut differ = 0;
    for (q, d, _, vmax) in &results {
        if *d != Direction::Up {
            continue;
        }
        let down = results
            .iter()
            .find(|r| r.1 == Direction::Down && r.0 == *q)
            .unwrap();
        // Coexistence: the down sweep rests on the equilibrium while the up sweep impacts.
        if down.2 == Class::Equilibrium && *vmax > 1.0 {
            differ += 1;
            // Independent: that equilibrium is linearly stable.
            let v = valve(*q, 40.0);
            let y1 = v.equilibrium_lift();
            assert!(analyse(&v, &[y1, 0.0, y1 + 40.0]).stable, "q = {q}");
        }
    }
    assert!(differ >= 1, "{results:?}");
}

#[test]
fn axes_grids_and_shards() {
    let a = Axis::parse("q", "0.5:10:20").unwrap();
    assert_eq!((a.n, a.value(0), a.value(19)), (20, 0.5, 10.0));
    for bad in ["1:2", "a:2:3", "1:2:0", "1:1:5", "1:inf:3"] {
        assert!(Axis::parse("q", bad).is_err(), "{bad}");
    }
    let g = Grid {
        first: Axis::new("q", 0.0, 1.0, 3).unwrap(),
        second: Axis::new("delta", 1.0, 2.0, 4).unwrap(),
    };
    assert_eq!(g.len(), 12);
    assert_eq!(g.point(5), (0.5, 1.0 + 1.0 / 3.0));
    // Shards partition the grid.
    let shards: Vec<Shard> = (0..5)
        .map(|i| Shard::parse(&format!("{i}/5")).unwrap())
        .collect();
    for i in 0..g.len() {
        assert_eq!(shards.iter().filter(|s| s.contains(i)).count(), 1);
    }
    for bad in ["5/5", "1", "a/3", "0/0"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
}

#[test]
fn a_fresh_sweep_runs_every_value_from_its_start_and_a_stopped_watch_ends_any_sweep() {
    use poppet::cont::Watch;
    use poppet::sweep::sweep_watched;
    // Fresh: each value's attractor is the one found from the common start on its own (the
    // values run in parallel, delivered in axis order).
    let axis = Axis::new("q", 1.0, 8.0, 8).unwrap();
    let start = valve(1.0, 10.0);
    let w = WindowSettings::default();
    let y0 = [0.1, 0.0, 10.0];
    let mut got = Vec::new();
    sweep_watched(
        &start,
        &axis,
        Direction::Fresh,
        y0,
        &opts(),
        &w,
        &Watch::default(),
        &mut |p| got.push((p.value, p.attractor.clone())),
    )
    .unwrap();
    assert_eq!(got.len(), 8);
    for (i, (q, a)) in got.iter().enumerate() {
        assert_eq!(*q, axis.value(i));
        let alone = attractor(&valve(*q, 10.0), y0, &opts(), &w).unwrap();
        assert_eq!(a.class, alone.class, "q = {q}");
        assert_eq!(a.y_end, alone.y_end, "q = {q}");
    }
    // A watch already past its deadline: no value is computed, in any direction.
    let past = Watch {
        deadline: Some(std::time::Instant::now()),
        cancel: None,
    };
    for d in [Direction::Up, Direction::Down, Direction::Fresh] {
        let mut n = 0;
        let r = sweep_watched(&start, &axis, d, y0, &opts(), &w, &past, &mut |_| n += 1);
        assert!(
            matches!(r, Err(poppet::Error::Interrupted(_))),
            "{d:?}: {r:?}"
        );
        assert_eq!(n, 0);
    }
}
