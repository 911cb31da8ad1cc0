//! A run ends at its end time, also inside a chatter sequence: end times placed inside
//! sequences, on the bouncing ball against its closed form and on the valve against runs
//! with every impact resolved. No event lies after the end time, the impacts before it are
//! counted, and the end state is the state at the end time.

use poppet::ball::BouncingBall;
use poppet::model::ImpactingSystem;
use poppet::sim::{ChatterMode, Event, Recorder, RunStats, SimOptions, Simulator, Stop};
use poppet::valve::{Valve, ValveParams};

fn run<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    opts: SimOptions,
    y0: [f64; N],
    t_end: f64,
) -> (RunStats<N>, Recorder<N>) {
    let mut rec = Recorder::default();
    let stats = Simulator::new(m, opts)
        .unwrap()
        .run(0.0, y0, t_end, &mut rec)
        .unwrap();
    assert_eq!(stats.stop, Stop::Completed, "t_end {t_end}");
    (stats, rec)
}

/// The latest time of any event.
fn last_event_time<const N: usize>(rec: &Recorder<N>) -> f64 {
    rec.events
        .iter()
        .map(|e| match *e {
            Event::Chatter { t_start, t_end, .. } => t_start.max(t_end),
            other => other.time_state().0,
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Impacts before the end, resolved or summed.
fn impacts<const N: usize>(stats: &RunStats<N>) -> u64 {
    stats.impacts + stats.impacts_summed
}

/// The ball dropped from rest at height 1: impact `k` at the closed-form time, flights of
/// `2 v_k / g` with `v_k = r^k v0`. Fifty end times inside its chatter, from half-way to
/// 1e-9 before the accumulation: the count of impacts before each is the closed form's and
/// the end state the flight's at that time, in both chatter modes of the simulator (the
/// series flights, and the cubic map alone at a coarse tolerance).
#[test]
fn the_ball_ends_at_its_end_time_inside_chatter() {
    let ball = BouncingBall::new(9.81, 0.8).unwrap();
    let (h0, g, r) = (1.0, ball.g, ball.r);
    let t_acc = ball.accumulation_time(h0);
    let t0 = ball.impact_time(h0, 0);
    let v0 = g * t0;
    let mut checked = 0;
    for i in 0..50 {
        // Distance to the accumulation, log-spaced.
        let d = (t_acc - t0) * 0.5 * (1e-9 / (0.5 * (t_acc - t0))).powf(i as f64 / 49.0);
        let t_end = t_acc - d;
        // The closed form: the last impact k at or before t_end.
        let mut k = 0u32;
        while ball.impact_time(h0, k + 1) <= t_end {
            k += 1;
        }
        let tk = ball.impact_time(h0, k);
        let vk = r.powi(k as i32 + 1) * v0;
        let s = t_end - tk;
        let x = vk * s - 0.5 * g * s * s;
        let v = vk - g * s;
        // An impact within 1e-11 of the end may fall either side.
        let near = (ball.impact_time(h0, k + 1) - t_end).abs().min(s) < 1e-11;
        for chatter_tol in [1e-11, 1e-6] {
            let mut opts = SimOptions::at_tolerance(1e-12);
            opts.chatter = ChatterMode::Sum { tol: chatter_tol };
            let (stats, rec) = run(&ball, opts, [h0, 0.0], t_end);
            assert!(
                last_event_time(&rec) <= t_end,
                "t_end {t_end}: an event at {}",
                last_event_time(&rec)
            );
            assert_eq!(stats.t_end, t_end);
            assert_eq!(stats.sticks, 0, "t_end {t_end}: the ball stuck early");
            let n = impacts(&stats);
            if near {
                assert!(n.abs_diff(k as u64 + 1) <= 1, "{n} vs {}", k + 1);
                continue;
            }
            assert_eq!(
                n,
                k as u64 + 1,
                "t_end {t_end} (d {d:e}, tol {chatter_tol:e})"
            );
            // The run's times are exact but for rounding and the chatter tolerance: the
            // state is the flight's within what a time error `dt` moves it.
            let [xe, ve] = stats.y_end;
            let dt = 1e-12 * t_acc;
            assert!(
                (xe - x).abs() <= vk * dt + 1e-300 && (ve - v).abs() <= g * dt,
                "t_end {t_end} (d {d:e}, tol {chatter_tol:e}): ({xe:e}, {ve:e}) vs ({x:e}, {v:e})"
            );
            checked += 1;
        }
    }
    assert!(checked >= 90, "{checked}");
}

fn valve(q: f64, delta: f64) -> Valve {
    Valve::new(ValveParams {
        q,
        delta,
        ..ValveParams::default()
    })
    .unwrap()
}

/// The valve at (q, δ) = (0.1, 20) and (0.05, 15), each cycle started at its release point: fifty
/// end times placed inside each first chatter sequence, from its first impact to 1e-7 before
/// its accumulation. The summed run and one with every impact resolved (down to impact speed
/// 1e-13) count the same impacts before the end and end in the same state, and neither
/// reports an event after the end.
#[test]
fn the_valve_ends_at_its_end_time_inside_chatter() {
    let mut checked = 0;
    for (q, delta) in [(0.1, 20.0), (0.05, 15.0)] {
        let v = valve(q, delta);
        let y0 = [0.0, 0.0, delta];
        let summed = SimOptions::at_tolerance(1e-12);
        let mut resolved = SimOptions::at_tolerance(1e-12);
        resolved.chatter = ChatterMode::Resolve;
        resolved.velocity_floor = 1e-13;
        // The first sequence: from the impact before its summing starts to its accumulation.
        let (_, whole) = run(&v, summed, y0, 10.0);
        let (t_first, t_acc) = whole
            .events
            .iter()
            .find_map(|e| match *e {
                Event::Chatter {
                    t_start,
                    t_end,
                    complete: true,
                    ..
                } => Some((t_start, t_end)),
                _ => None,
            })
            .expect("a first chatter sequence");
        let first_impact = whole
            .impacts()
            .iter()
            .map(|&(t, _)| t)
            .filter(|&t| t < t_first)
            .fold(0.0, f64::max);
        for i in 0..50 {
            let span = t_acc - first_impact;
            let d = span * (1e-7 / span).powf(i as f64 / 49.0) * 0.999;
            let t_end = t_acc - d;
            let (s, rs) = run(&v, summed, y0, t_end);
            let (r, rr) = run(&v, resolved, y0, t_end);
            for (label, rec) in [("summed", &rs), ("resolved", &rr)] {
                assert!(
                    last_event_time(rec) <= t_end,
                    "δ {delta}, {label}, t_end {t_end}: an event at {}",
                    last_event_time(rec)
                );
            }
            assert_eq!(s.t_end, t_end);
            assert_eq!(
                s.sticks, 0,
                "δ {delta}, t_end {t_end}: stuck before the end"
            );
            // An impact of the resolved run within 1e-8 of the end may fall either side.
            let close = rr.impacts().iter().any(|&(t, _)| t_end - t < 1e-8);
            let (ns, nr) = (impacts(&s), r.impacts);
            if close {
                assert!(
                    ns.abs_diff(nr) <= 1,
                    "δ {delta}, t_end {t_end}: {ns} vs {nr}"
                );
                continue;
            }
            assert_eq!(ns, nr, "δ {delta}, t_end {t_end} (d {d:e})");
            for c in 0..3 {
                let (a, b) = (s.y_end[c], r.y_end[c]);
                assert!(
                    (a - b).abs() <= 1e-8 * (1.0 + b.abs()),
                    "δ {delta}, t_end {t_end} (d {d:e}), component {c}: {a:e} vs {b:e}"
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 80, "{checked}");
}
