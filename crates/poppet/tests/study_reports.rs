//! Studies as values: every study's JSON reads back into the same study and reruns to the
//! identical report (wall times aside); and a cancel during each long study (diagram, chart,
//! map, check, basins, branch, sweep, simulation) ends it within 100 ms with a partial result
//! marked as such.

use poppet::cont::BranchStop;
use poppet::study::{Deadline, Observer, Quiet, StopReason, Study};
use poppet::sweep::{sweep_watched, Axis, Direction, GridJob, Shard, WindowSettings};
use poppet::valve::studies::{
    BranchStart, BranchStudy, ChartStudy, ChatterGeometryStudy, CheckStudy, CurveKind, CurveStudy,
    DiagramStudy, EquilibriumBranchStudy, HopfCurveStudy, HopfScan, MapStudy, OrbitStudy,
    SimulationStudy, SweepStudy,
};
use poppet::valve::units::PhysicalValve;
use poppet::valve::{Valve, ValveParams};
use serde_json::Value;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn valve(q: f64, delta: f64) -> Valve {
    Valve::new(ValveParams {
        q,
        delta,
        ..ValveParams::default()
    })
    .unwrap()
}

fn example(name: &str) -> PhysicalValve {
    let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A report's JSON without its wall times (the one thing a rerun may change).
fn timeless(mut v: Value) -> Value {
    fn strip(v: &mut Value) {
        match v {
            Value::Object(m) => {
                m.retain(|k, _| !k.contains("wall"));
                m.values_mut().for_each(strip);
            }
            Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    strip(&mut v);
    v
}

/// JSON → study → run → report, and the report's own study read back and run again: the two
/// reports agree.
fn round_trip<S: Study>(json: &str, model: &S::Model) -> Value
where
    S::Output: serde::Serialize,
{
    let study: S = serde_json::from_str(json).unwrap_or_else(|e| panic!("{json}: {e}"));
    let first = study.run(model, &Quiet).unwrap();
    assert_eq!(first.kind, S::KIND);
    assert_eq!(first.stop, StopReason::Finished);
    let first = serde_json::to_value(&first).unwrap();
    let again: S = serde_json::from_value(first["study"].clone()).unwrap();
    let second = serde_json::to_value(again.run(model, &Quiet).unwrap()).unwrap();
    assert_eq!(timeless(first.clone()), timeless(second), "{}", S::KIND);
    assert_eq!(first["poppet_version"], env!("CARGO_PKG_VERSION"));
    first
}

#[test]
fn every_study_reruns_from_its_json_to_the_same_report() {
    let v = valve(2.0, 10.0);
    let chart = serde_json::to_string(&ChartStudy::new((0.05, 14.0), (1.0, 20.0), 6)).unwrap();
    let r = round_trip::<ChartStudy>(&chart, &v);
    assert!(
        r["failures"].as_array().unwrap().is_empty(),
        "{}",
        r["failures"]
    );
    let stop_valve = Valve::new(ValveParams::default().with_lift_max(1.0).unwrap()).unwrap();
    round_trip::<ChartStudy>(&chart, &stop_valve);
    let diagram = serde_json::to_string(&DiagramStudy::new((0.05, 10.0), 24)).unwrap();
    let r = round_trip::<DiagramStudy>(&diagram, &v);
    assert!(!r["output"]["equilibrium"].as_array().unwrap().is_empty());
    let branch = serde_json::to_string(&BranchStudy {
        with_equilibrium: true,
        ..BranchStudy::new(BranchStart::Hopf, "q", None)
    })
    .unwrap();
    round_trip::<BranchStudy>(&branch, &v);
    let orbit_branch =
        serde_json::to_string(&BranchStudy::new(BranchStart::Orbit, "q", Some(2.5))).unwrap();
    round_trip::<BranchStudy>(&orbit_branch, &v);
    let curve = serde_json::to_string(&CurveStudy::new(CurveKind::Grazing, (5.0, 15.0))).unwrap();
    round_trip::<CurveStudy>(&curve, &v);
    round_trip::<HopfScan>(&serde_json::to_string(&HopfScan::DEFAULT).unwrap(), &v);
    round_trip::<HopfCurveStudy>(r#"{"delta_min": 1.0, "delta_max": 20.0, "q_max": 1e4}"#, &v);
    round_trip::<OrbitStudy>(&serde_json::to_string(&OrbitStudy::default()).unwrap(), &v);
    let basins = ChatterGeometryStudy {
        y2: Axis::new("y2", -0.75, -0.005, 8).unwrap(),
        y3: Some(Axis::new("y3", 17.2, 20.0, 8).unwrap()),
        preimages: 2,
        tol: 1e-10,
    };
    round_trip::<ChatterGeometryStudy>(&serde_json::to_string(&basins).unwrap(), &valve(0.1, 20.0));
    let physical = example("hand-valve");
    let check = CheckStudy {
        points: 6,
        ..CheckStudy::default()
    };
    round_trip::<CheckStudy>(&serde_json::to_string(&check).unwrap(), &physical);
    let r = round_trip::<SimulationStudy>(
        &serde_json::to_string(&SimulationStudy::new(40.0)).unwrap(),
        &valve(0.1, 20.0),
    );
    assert!(
        r["output"]["sticks"].as_u64().unwrap() > 0,
        "{}",
        r["output"]
    );
    let sweep = SweepStudy {
        n: 12,
        ..SweepStudy::new("q", 1.0, 9.5)
    };
    let r = round_trip::<SweepStudy>(&serde_json::to_string(&sweep).unwrap(), &v);
    assert_eq!(r["output"].as_array().unwrap().len(), 24);
    let eq = EquilibriumBranchStudy {
        param: "q".into(),
        to: 10.0,
    };
    let r = round_trip::<EquilibriumBranchStudy>(
        &serde_json::to_string(&eq).unwrap(),
        &valve(0.05, 10.0),
    );
    assert!(r["output"]["points"].as_array().unwrap().len() > 10);
}

/// Raises a flag `after` the study starts.
fn cancel_after(after: Duration) -> (Deadline, Arc<AtomicBool>, std::thread::JoinHandle<Instant>) {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    let raiser = std::thread::spawn(move || {
        std::thread::sleep(after);
        f.store(true, Ordering::SeqCst);
        Instant::now()
    });
    (Deadline::on(flag.clone()), flag, raiser)
}

/// Runs `work` under a control cancelled after 300 ms; the work must still be running then,
/// and must return within 100 ms of the cancel, marked as stopped.
fn stops_promptly(name: &str, work: impl FnOnce(&dyn Observer) -> bool) {
    let (control, _flag, raiser) = cancel_after(Duration::from_millis(300));
    let marked = work(&control);
    let end = Instant::now();
    let raised = raiser.join().unwrap();
    assert!(
        end >= raised,
        "{name}: finished before the cancel (make it longer)"
    );
    let late = end - raised;
    eprintln!("{name}: returned {late:?} after the cancel");
    assert!(
        late < Duration::from_millis(100),
        "{name}: returned {late:?} after the cancel"
    );
    assert!(
        marked,
        "{name}: the partial result is not marked as stopped"
    );
}

#[test]
fn a_cancel_ends_every_long_study_within_100_ms_with_its_partial_result_marked() {
    let v = valve(2.0, 10.0);
    stops_promptly("diagram", |c| {
        let r = DiagramStudy::new((0.05, 10.0), 2000).run(&v, c).unwrap();
        r.stop == StopReason::Interrupted && r.output.interrupted
    });
    stops_promptly("chart", |c| {
        let r = ChartStudy::new((0.05, 14.0), (1.0, 20.0), 200)
            .run(&v, c)
            .unwrap();
        r.stop == StopReason::Interrupted
    });
    stops_promptly("map", |c| {
        let study = ChartStudy::new((0.05, 14.0), (1.0, 20.0), 300)
            .map_study(&v)
            .unwrap();
        let mut n = 0;
        let o = study
            .run(
                GridJob {
                    len: study.grid.len(),
                    shard: Shard::ALL,
                    done: None,
                },
                &mut |_: usize, _| {
                    n += 1;
                    Ok(())
                },
                c,
            )
            .unwrap();
        o.interrupted && o.computed == n && n < study.grid.len()
    });
    stops_promptly("basins", |c| {
        let study = ChatterGeometryStudy {
            y2: Axis::new("y2", -0.75, -0.005, 1000).unwrap(),
            y3: Some(Axis::new("y3", 17.2, 20.0, 1000).unwrap()),
            preimages: 5,
            tol: 1e-10,
        };
        let r = study.run(&valve(0.1, 20.0), c).unwrap();
        r.stop == StopReason::Interrupted && r.output.preimages.is_empty()
    });
    stops_promptly("branch", |c| {
        // The period-1 orbit followed in δ up to 10⁴ at a tight tolerance: about 2 s of work.
        let study = BranchStudy {
            tol: 1e-12,
            ..BranchStudy::new(BranchStart::Orbit, "delta", Some(1e4))
        };
        let r = study.run(&v, c).unwrap();
        r.stop == StopReason::Interrupted && r.output.stop == Some(BranchStop::Interrupted)
    });
    stops_promptly("sweep", |c| {
        let axis = Axis::new("q", 0.05, 10.0, 100_000).unwrap();
        let window = WindowSettings::DEFAULT;
        let o = poppet::sim::SimOptions::at_tolerance(1e-8);
        let r = sweep_watched(
            &v,
            &axis,
            Direction::Fresh,
            v.default_start(),
            &o,
            &window,
            &c.watch(),
            &mut |_| {},
        );
        matches!(r, Err(poppet::Error::Interrupted(_)))
    });
    stops_promptly("simulation", |c| {
        let r = SimulationStudy::new(1e7).run(&v, c).unwrap();
        r.stop == StopReason::Interrupted && r.output.t_end < 1e7
    });
    let physical = example("oil-valve");
    stops_promptly("check", |c| {
        let study = CheckStudy {
            points: 400,
            ..CheckStudy::default()
        };
        let r = study.run(&physical, c).unwrap();
        r.stop == StopReason::Interrupted && r.output.verdicts.iter().all(|v| v.pass.is_none())
    });
    // A stop the study never hears is no stop: the same map with no control runs to its end.
    let study = MapStudy::over(
        &v,
        poppet::sweep::Grid::new(
            Axis::new("delta", 1.0, 20.0, 3).unwrap(),
            Axis::new("q", 0.05, 14.0, 3).unwrap(),
        )
        .unwrap(),
        true,
    );
    assert_eq!(study.compute(&Quiet).unwrap().iter().flatten().count(), 9);
}
