//! Contact location on one step's dense output: the seat reached inside a step, a departure
//! that never rises, and the cheap test that skips steps that cannot reach the seat, on free
//! fall, where the interpolant of the parabola is exact.

use poppet::flow::{Dense, Dop853, Step, StepperOptions};
use poppet::model::Frame;
use poppet::sim::contact::{may_touch, scan, SAMPLES};

/// One step of free fall `x'' = -1` from `(x, v)` over `h`, with its stepper.
fn fall_step(x: f64, v: f64, h: f64) -> (Step<[f64; 2]>, Dop853<[f64; 2]>) {
    let f = |y: &[f64; 2]| Some([y[1], -1.0]);
    let mut st: Dop853<[f64; 2]> = Dop853::new(StepperOptions::default());
    let y = [x, v];
    let fy = f(&y).unwrap();
    let (y1, f1, _) = st.attempt(&f, &y, &fy, h).unwrap();
    let step = Step {
        t0: 0.0,
        h,
        y0: y,
        f0: fy,
        y1,
        f1,
        h_next: h,
    };
    (step, st)
}

/// Its dense output (the interpolant of a quadratic is exact).
fn fall(x: f64, v: f64, h: f64) -> Dense<[f64; 2]> {
    let (step, mut st) = fall_step(x, v, h);
    st.dense(&|y: &[f64; 2]| Some([y[1], -1.0]), &step).unwrap()
}

#[test]
fn a_departure_with_no_upward_motion_is_a_contact_at_its_start() {
    for v in [0.0, -1e-3, -0.5] {
        let d = fall(0.0, v, 0.5);
        let s = scan(&d, 0, 1, Frame::SEAT, true, false, SAMPLES, None);
        assert_eq!(s.contact, Some(0.0), "leaving at v = {v}");
    }
    // Leaving upwards, it rises first and comes back at t = 2v, the parabola's root.
    for v in [0.05, 0.2] {
        let d = fall(0.0, v, 0.5);
        let s = scan(&d, 0, 1, Frame::SEAT, true, true, SAMPLES, None);
        let t = d.time(s.contact.expect("a contact"));
        assert!(
            (t - 2.0 * v).abs() < 1e-12,
            "leaving at v = {v}: back at {t}"
        );
        assert_eq!(s.maxima.len(), 1);
        assert!((d.time(s.maxima[0]) - v).abs() < 1e-12);
    }
}

#[test]
fn a_step_above_the_seat_that_cannot_reach_it_is_skipped_and_one_that_can_is_not() {
    // Falling from 1 at rest: x = 1 - t²/2 reaches the seat at √2.
    let step = |x, v, h| fall_step(x, v, h).0;
    assert!(!may_touch(&step(1.0, 0.0, 0.5), 0, 1, Frame::SEAT));
    assert!(may_touch(&step(1.0, 0.0, 1.5), 0, 1, Frame::SEAT));
}
