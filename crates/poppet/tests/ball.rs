//! The bouncing ball: impact times and the Zeno accumulation time against the closed-form
//! geometric series.

use poppet::ball::BouncingBall;
use poppet::sim::{ChatterMode, Event, Recorder, SimOptions, Simulator, Stop};

const H0: f64 = 1.0;

fn run(ball: &BouncingBall, opts: SimOptions, t_end: f64) -> Recorder<2> {
    let mut rec = Recorder::default();
    let s = Simulator::new(ball, opts)
        .unwrap()
        .run(0.0, [H0, 0.0], t_end, &mut rec)
        .unwrap();
    assert_eq!(s.stop, Stop::Completed);
    rec
}

#[test]
fn resolved_impact_times_match_the_geometric_series() {
    let ball = BouncingBall::new(9.81, 0.7).unwrap();
    let o = SimOptions {
        chatter: ChatterMode::Resolve,
        velocity_floor: 1e-6,
        ..SimOptions::default()
    };
    let rec = run(&ball, o, 3.0);
    let imp = rec.impacts();
    assert!(imp.len() > 30);
    for (k, (t, y)) in imp.iter().take(30).enumerate() {
        let exact = ball.impact_time(H0, k as u32);
        assert!(
            (t - exact).abs() <= 1e-12 * exact,
            "impact {k}: {t} vs {exact}"
        );
        let v_exact = -(2.0 * 9.81 * H0).sqrt() * 0.7f64.powi(k as i32);
        assert!(
            (y[1] - v_exact).abs() <= 1e-11 * v_exact.abs().max(1e-3),
            "impact {k}: v {} vs {v_exact}",
            y[1]
        );
    }
}

#[test]
fn chatter_map_gives_the_accumulation_time() {
    for r in [0.5, 0.8, 0.95] {
        let ball = BouncingBall::new(9.81, r).unwrap();
        let rec = run(&ball, SimOptions::default(), 200.0);
        let stick = rec
            .events
            .iter()
            .find_map(|e| match e {
                Event::Stick { t, .. } => Some(*t),
                _ => None,
            })
            .expect("the ball comes to rest");
        let exact = ball.accumulation_time(H0);
        assert!(
            (stick - exact).abs() <= 1e-12 * exact,
            "r = {r}: {stick} vs {exact}"
        );
        assert!(!rec.of_kind("chatter").is_empty());
        assert!(
            rec.of_kind("release").is_empty(),
            "the ball never lifts off"
        );
    }
}

#[test]
fn resolved_chatter_reports_the_unresolved_tail_as_its_error() {
    let ball = BouncingBall::new(9.81, 0.8).unwrap();
    let o = SimOptions {
        chatter: ChatterMode::Resolve,
        velocity_floor: 1e-4,
        ..SimOptions::default()
    };
    let rec = run(&ball, o, 20.0);
    let (t, err) = rec
        .events
        .iter()
        .find_map(|e| match e {
            Event::Stick { t, error, .. } => Some((*t, *error)),
            _ => None,
        })
        .unwrap();
    let exact = ball.accumulation_time(H0);
    assert!(t < exact && exact - t <= err * (1.0 + 1e-9) && exact - t >= 0.5 * err);
}
