//! Samples inside summed chatter show the motion: every sample of a summed sequence against
//! the bouncing ball's closed form and against valve runs with every bounce resolved, within
//! the bound the options state (bounces below `min_lift` of the first drawn on the seat).

use poppet::ball::BouncingBall;
use poppet::model::{ImpactingSystem, VectorField};
use poppet::sim::{
    ChatterMode, ChatterSamples, Event, Recorder, Sampling, SimOptions, Simulator, Stop,
};
use poppet::valve::{Valve, ValveParams};

fn run<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    opts: SimOptions,
    y0: [f64; N],
    t_end: f64,
) -> Recorder<N> {
    let mut rec = Recorder::default();
    let stats = Simulator::new(m, opts)
        .unwrap()
        .run(0.0, y0, t_end, &mut rec)
        .unwrap();
    assert_eq!(stats.stop, Stop::Completed);
    rec
}

const MIN_LIFT: f64 = 1e-9;

fn sampled(dt: f64) -> SimOptions {
    let mut o = SimOptions::at_tolerance(1e-12);
    o.sampling = Sampling::Every(dt);
    o.chatter_samples = ChatterSamples::Motion { min_lift: MIN_LIFT };
    o
}

/// The ball dropped from rest at height 1 with fifty restitutions from 0.5 to 0.95: every
/// uniform sample (1e-3 apart) through its summed chatter lies on the closed-form flight of
/// its time, within `MIN_LIFT` of the first bounce's height (the bounces drawn on the floor)
/// and what a time error of 1e-12 of the run moves it.
#[test]
fn samples_of_the_balls_summed_chatter_lie_on_its_flights() {
    let mut samples = 0;
    for i in 0..50 {
        let r = 0.5 + 0.45 * i as f64 / 49.0;
        let ball = BouncingBall::new(9.81, r).unwrap();
        let (h0, g) = (1.0, ball.g);
        let t0 = ball.impact_time(h0, 0);
        let v0 = g * t0;
        let t_acc = ball.accumulation_time(h0);
        let rec = run(&ball, sampled(1e-3), [h0, 0.0], t_acc + 0.5);
        assert!(
            rec.of_kind("chatter").len() == 1,
            "r {r}: one summed sequence"
        );
        let first_bounce = (r * v0).powi(2) / (2.0 * g);
        let mut k = 0u32;
        for &(t, [x, v]) in &rec.samples {
            let (xe, ve) = if t < t0 {
                (h0 - 0.5 * g * t * t, -g * t)
            } else if t >= t_acc {
                (0.0, 0.0)
            } else {
                while ball.impact_time(h0, k + 1) <= t {
                    k += 1;
                }
                let s = t - ball.impact_time(h0, k);
                let vk = r.powi(k as i32 + 1) * v0;
                (vk * s - 0.5 * g * s * s, vk - g * s)
            };
            let dt = 1e-12 * t_acc;
            let (vmax, lift) = (v0, MIN_LIFT * first_bounce);
            assert!(
                (x - xe).abs() <= lift + vmax * dt,
                "r {r}, t {t}: height {x:e} vs {xe:e}"
            );
            // The bounces drawn on the floor lose their speed, at most that of a flight of
            // the height drawn flat.
            let v_flat = (2.0 * g * lift).sqrt();
            assert!(
                (v - ve).abs() <= v_flat + g * dt,
                "r {r}, t {t}: velocity {v:e} vs {ve:e}"
            );
            samples += 1;
        }
    }
    assert!(samples >= 50 * 2000, "{samples}");
}

fn valve(q: f64, delta: f64) -> Valve {
    Valve::new(ValveParams {
        q,
        delta,
        ..ValveParams::default()
    })
    .unwrap()
}

/// The valve's first chatter sequence from its release point over a grid of (q, δ): every
/// uniform sample from the sequence's first impact to its accumulation, against a run with
/// every bounce resolved down to impact speed 1e-9 (the bounces it leaves out are lower than
/// 1e-18). Lift within `MIN_LIFT` of the first bounce plus 1e-10, pressure within 1e-9 (the
/// two runs' integration at 1e-12 over a few time units), velocity within that and the speed
/// of a bounce `MIN_LIFT` high (the bounces drawn on the seat).
#[test]
fn samples_of_the_valves_summed_chatter_match_resolved_bounces() {
    let mut sequences = 0;
    for qi in 0..10 {
        for di in 0..10 {
            let (q, delta) = (0.02 + 0.02 * qi as f64, 12.0 + 2.0 * di as f64);
            let v = valve(q, delta);
            let y0 = [0.0, 0.0, delta];
            let a = run(&v, sampled(1e-3), y0, 5.0);
            let Some((t_start, t_acc)) = a.events.iter().find_map(|e| match *e {
                Event::Chatter {
                    t_start,
                    t_end,
                    complete: true,
                    ..
                } => Some((t_start, t_end)),
                _ => None,
            }) else {
                continue;
            };
            let mut resolved = sampled(1e-3);
            resolved.chatter = ChatterMode::Resolve;
            resolved.velocity_floor = 1e-9;
            let b = run(&v, resolved, y0, 5.0);
            // The sequence: from the run's first impact (its first flight from the release
            // point ends the lift-off), its first bounce's height from the state after it.
            let impacts = a.impacts();
            let (first, before) = impacts[0];
            assert!(first <= t_start);
            let after = v.impact(&before);
            let lift0 = after[1].powi(2) / (2.0 * -v.rhs(&after)[1]);
            assert_eq!(a.samples.len(), b.samples.len());
            for (sa, sb) in a.samples.iter().zip(&b.samples) {
                assert_eq!(sa.0, sb.0);
                if sa.0 < first || sa.0 > t_acc {
                    continue;
                }
                let d: Vec<f64> = (0..3).map(|c| (sa.1[c] - sb.1[c]).abs()).collect();
                let flat = MIN_LIFT * lift0;
                let v_flat = (2.0 * -v.rhs(&sb.1)[1].min(0.0) * flat).sqrt();
                assert!(
                    d[0] <= flat + 1e-10 && d[1] <= v_flat + 1e-9 && d[2] <= 1e-9,
                    "q {q}, δ {delta}, t {}: {:?} vs {:?}",
                    sa.0,
                    sa.1,
                    sb.1
                );
            }
            sequences += 1;
        }
    }
    assert!(sequences >= 50, "{sequences} sequences");
}

/// Step samples show the bounces too (the flights' own step ends), and the compact form
/// still draws the whole sequence on the seat.
#[test]
fn step_samples_show_the_bounces_and_the_compact_form_stays_on_the_seat() {
    let v = valve(0.1, 20.0);
    let y0 = [0.0, 0.0, 20.0];
    let mut o = SimOptions::at_tolerance(1e-10);
    o.sampling = Sampling::Steps;
    let rec = run(&v, o, y0, 3.2);
    let (t_start, t_acc) = rec
        .events
        .iter()
        .find_map(|e| match *e {
            Event::Chatter { t_start, t_end, .. } => Some((t_start, t_end)),
            _ => None,
        })
        .unwrap();
    let inside = |r: &Recorder<3>, from: f64| -> Vec<f64> {
        r.samples
            .iter()
            .filter(|s| s.0 > from && s.0 < t_acc)
            .map(|s| s.1[0])
            .collect()
    };
    // From the sequence's first impact, the bounces rise and fall between step samples.
    let first = rec.impacts()[0].0;
    let lifts = inside(&rec, first);
    let bounces = lifts
        .windows(3)
        .filter(|w| w[1] > w[0] && w[1] > w[2])
        .count();
    assert!(bounces >= 20, "{bounces} bounces drawn");
    let times: Vec<f64> = rec.samples.iter().map(|s| s.0).collect();
    assert!(
        times.windows(2).all(|w| w[0] <= w[1]),
        "samples out of order"
    );
    o.chatter_samples = ChatterSamples::Seat;
    let compact = run(&v, o, y0, 3.2);
    assert!(inside(&compact, t_start).iter().all(|&x| x == 0.0));
    let compact_bounces = inside(&compact, first)
        .windows(3)
        .filter(|w| w[1] > w[0] && w[1] > w[2])
        .count();
    assert!(compact_bounces < bounces, "{compact_bounces} vs {bounces}");
}

/// The run is the same whatever it samples: events, end state, steps and evaluations alike
/// (samples only draw it), on the valve through chatter and sticking and on the ball.
#[test]
fn what_a_run_samples_does_not_change_the_run() {
    let v = valve(0.1, 20.0);
    let ball = BouncingBall::new(9.81, 0.8).unwrap();
    let samplings = [
        Sampling::None,
        Sampling::Steps,
        Sampling::Dense(4),
        Sampling::Every(1e-3),
    ];
    let mut base = None;
    let mut ball_base = None;
    for s in samplings {
        let mut o = SimOptions::at_tolerance(1e-10);
        o.sampling = s;
        let mut rec = Recorder::default();
        let stats = Simulator::new(&v, o)
            .unwrap()
            .run(0.0, [0.1, 0.0, 20.0], 40.0, &mut rec)
            .unwrap();
        let got = (rec.events, stats.y_end, stats.steps, stats.nfev);
        match &base {
            None => base = Some(got),
            Some(b) => assert_eq!(&got, b, "{s:?}"),
        }
        let mut rec = Recorder::default();
        let stats = Simulator::new(&ball, o)
            .unwrap()
            .run(0.0, [1.0, 0.0], 5.0, &mut rec)
            .unwrap();
        let got = (rec.events, stats.y_end, stats.steps, stats.nfev);
        match &ball_base {
            None => ball_base = Some(got),
            Some(b) => assert_eq!(&got, b, "ball {s:?}"),
        }
    }
}
