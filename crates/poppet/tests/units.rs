//! Physical units: the hand-computed valve, the round trip physical → dimensionless → physical,
//! unit parsing, and the scaling symmetry that makes the lift scale free (checked by simulation).

use poppet::sim::{Event, Recorder, SimOptions, Simulator};
use poppet::valve::units::{FlowRate, Length, PhysicalValve, Pressure, Scaling};
use poppet::valve::{Valve, ValveParams};
use std::path::Path;

fn example(name: &str) -> PhysicalValve {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    toml::from_str(&text).unwrap()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

#[test]
fn hand_computed_valve_maps_onto_the_reference_point() {
    // The numbers in examples/hand-valve.toml were chosen so every group is round (see its header).
    let v = example("hand-valve.toml");
    let (p, sc) = v.dimensionless().unwrap();
    for (got, want, what) in [
        (p.kappa, 1.25, "kappa"),
        (p.delta, 10.0, "delta"),
        (p.beta, 20.0, "beta"),
        (p.q, 2.0, "q"),
        (p.r, 0.8, "r"),
        (sc.lift.value(), 1e-3, "X"),
        (sc.pressure.value(), 4e4, "P"),
        (sc.time.value(), 1e-3, "1/ω0"),
        (sc.velocity.value(), 1.0, "X ω0"),
        (sc.flow.value(), 2e-4, "K X √P"),
        (v.set_pressure().value(), 4e5, "set pressure"),
    ] {
        assert!(close(got, want, 1e-12), "{what}: {got} vs {want}");
    }
    // The same valve with the lift scale given directly gives the same parameters.
    let mut w = v.clone();
    w.scaling = Scaling::Lift(Length::from_unit(1.0, "mm").unwrap());
    let (p2, _) = w.dimensionless().unwrap();
    assert!(close(p2.beta, 20.0, 1e-12) && close(p2.q, 2.0, 1e-12));
}

#[test]
fn round_trip_is_the_identity() {
    for name in ["hand-valve.toml", "oil-valve.toml", "water-valve.toml"] {
        let v = example(name);
        let (p, sc) = v.dimensionless().unwrap();
        let back = v.with_dimensionless(&p).unwrap();
        let (a, b) = (&v.poppet, &back.poppet);
        assert!(close(b.damping.value(), a.damping.value(), 1e-13), "{name}");
        assert!(close(
            b.precompression.value(),
            a.precompression.value(),
            1e-13
        ));
        assert!(close(
            back.chamber.volume.value(),
            v.chamber.volume.value(),
            1e-13
        ));
        assert!(close(back.pump.flow.value(), v.pump.flow.value(), 1e-13));
        assert_eq!(b.restitution, a.restitution);
        assert_eq!(back.scaling, Scaling::Lift(sc.lift));
        // and dimensionless → physical → dimensionless, at another point
        let target = ValveParams::new(0.7, 25.0, 8.0, 0.3, 0.5).unwrap();
        let (p3, sc3) = v
            .with_dimensionless(&target)
            .unwrap()
            .dimensionless()
            .unwrap();
        for (x, y) in [
            (p3.kappa, target.kappa),
            (p3.delta, target.delta),
            (p3.beta, target.beta),
            (p3.q, target.q),
            (p3.r, target.r),
        ] {
            assert!(close(x, y, 1e-12), "{name}: {x} vs {y}");
        }
        assert!(close(sc3.lift.value(), sc.lift.value(), 1e-15));
    }
}

#[test]
fn default_scaling_is_the_reference_beta() {
    let v = example("water-valve.toml");
    assert_eq!(v.scaling, Scaling::Beta(20.0));
    let (p, sc) = v.dimensionless().unwrap();
    assert!(close(p.beta, 20.0, 1e-12));
    // δ is the set pressure in units of P, q the flow in units of K X √P.
    assert!(close(
        sc.delta_of_set_pressure(v.set_pressure()),
        p.delta,
        1e-12
    ));
    assert!(close(sc.q_of(v.pump.flow), p.q, 1e-12));
    assert!(close(sc.flow_of(p.q).in_unit("l/min").unwrap(), 5.0, 1e-12));
}

#[test]
fn units_are_checked_when_parsed() {
    assert_eq!("12 mm".parse::<Length>().unwrap().value(), 0.012);
    assert!(close(
        "20 l/min".parse::<FlowRate>().unwrap().value(),
        20e-3 / 60.0,
        1e-15
    ));
    assert_eq!("2.5bar".parse::<Pressure>().unwrap().value(), 2.5e5);
    for bad in ["12", "12 bar", "mm", "1e400 mm", "NaN mm", ""] {
        let e = bad.parse::<Length>().unwrap_err().to_string();
        assert!(!e.is_empty(), "{bad}");
    }
    let e = "3 kg".parse::<Length>().unwrap_err().to_string();
    assert!(e.contains("not a unit of length"), "{e}");
}

#[test]
fn bad_physical_values_are_rejected() {
    let v = example("oil-valve.toml");
    let mut w = v.clone();
    w.poppet.restitution = 1.0;
    assert!(w
        .dimensionless()
        .unwrap_err()
        .to_string()
        .contains("restitution"));
    let mut w = v.clone();
    w.poppet.mass = poppet::valve::units::Mass::si(-1.0);
    assert!(w.dimensionless().unwrap_err().to_string().contains("mass"));
    let mut w = v.clone();
    w.seat.discharge_coefficient = 1.5;
    assert!(w.dimensionless().is_err());
    let mut w = v;
    w.pump.flow = FlowRate::si(f64::INFINITY);
    assert!(w.dimensionless().is_err());
    let text = "name = 'x'\n[poppet]\nmass = '1 kg'\nbogus = 1\n";
    let e = toml::from_str::<PhysicalValve>(text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 4"), "{e}");
}

/// The free lift scale is an exact symmetry: (δ, β, q) → (cδ, β/√c, c^{3/2} q) with the state
/// scaled by c gives the same impact times. Checked by simulating both valves.
#[test]
fn scaling_symmetry_holds_along_trajectories() {
    let c: f64 = 4.0;
    let a = Valve::new(ValveParams::new(1.25, 10.0, 20.0, 2.0, 0.8).unwrap()).unwrap();
    let b = Valve::new(
        ValveParams::new(1.25, 10.0 * c, 20.0 / c.sqrt(), 2.0 * c.powf(1.5), 0.8).unwrap(),
    )
    .unwrap();
    let opts = SimOptions::default();
    let impacts = |v: &Valve, y0: [f64; 3]| {
        let mut rec = Recorder::default();
        Simulator::new(v, opts)
            .unwrap()
            .run(0.0, y0, 30.0, &mut rec)
            .unwrap();
        rec.events
            .iter()
            .filter_map(|e| match e {
                Event::Impact { t, before, .. } => Some((*t, *before)),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
    let ia = impacts(&a, [0.1, 0.0, 10.0]);
    let ib = impacts(&b, [0.1 * c, 0.0, 10.0 * c]);
    assert!(ia.len() > 5);
    assert_eq!(ia.len(), ib.len());
    for ((ta, ya), (tb, yb)) in ia.iter().zip(&ib) {
        assert!((ta - tb).abs() < 1e-7, "{ta} vs {tb}");
        assert!((c * ya[1] - yb[1]).abs() < 1e-6 * c * ya[1].abs().max(1.0));
        assert!((c * ya[2] - yb[2]).abs() < 1e-6 * c * ya[2]);
    }
}
