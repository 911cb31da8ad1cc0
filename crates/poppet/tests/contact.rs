//! Contact location on one step's dense output: the seat reached inside a step, a departure
//! that never rises, and the cheap test that skips steps that cannot reach the seat, on free
//! fall, where the interpolant of the parabola is exact.

use poppet::flow::{Dense, Dop853, Step, StepperOptions};
use poppet::model::Frame;
use poppet::sim::contact::{may_touch, scan, SAMPLES};

/// One step of `x'' = accel` from `(x, v)` over `h`, with its stepper.
fn parabola_step(accel: f64, x: f64, v: f64, h: f64) -> (Step<[f64; 2]>, Dop853<[f64; 2]>) {
    let f = |y: &[f64; 2]| Some([y[1], accel]);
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
fn parabola(accel: f64, x: f64, v: f64, h: f64) -> Dense<[f64; 2]> {
    let (step, mut st) = parabola_step(accel, x, v, h);
    st.dense(&|y: &[f64; 2]| Some([y[1], accel]), &step)
        .unwrap()
}

/// One step of free fall `x'' = -1` from `(x, v)` over `h`, with its stepper.
fn fall_step(x: f64, v: f64, h: f64) -> (Step<[f64; 2]>, Dop853<[f64; 2]>) {
    parabola_step(-1.0, x, v, h)
}

/// Free fall's dense output.
fn fall(x: f64, v: f64, h: f64) -> Dense<[f64; 2]> {
    parabola(-1.0, x, v, h)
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

/// One step of `x'' = +1` (a parabola opening upwards: falling, it can dip through the
/// seat and come back), with its exact dense output.
fn rise(x: f64, v: f64, h: f64) -> Dense<[f64; 2]> {
    parabola(1.0, x, v, h)
}

#[test]
fn a_dip_through_the_seat_between_two_samples_is_found_with_and_without_the_bound() {
    // x = x0 + v0 t + t²/2 with its minimum at t = -v0 (between two of the eight samples of
    // a step of 0.8) a depth d below the seat: the first contact is at -v0 - √(2d), and both
    // neighbouring samples lie above the seat. Without a bound the scan must find it from
    // the minimum between the samples; with the exact bound (1) by halving.
    let mut checked = 0;
    for centre in [0.15, 0.25, 0.45, 0.65] {
        for depth in [1e-4, 1e-6, 1e-9] {
            let v0 = -centre;
            let x0 = 0.5 * v0 * v0 - depth;
            let d = rise(x0, v0, 0.8);
            for th in 1..SAMPLES {
                assert!(d.eval(th as f64 / SAMPLES as f64)[0] > 0.0);
            }
            let exact = centre - (2.0 * depth).sqrt();
            // The root is known to the interpolant's rounding (a few 1e-15 for values of a few
            // tenths, summed over its terms) over the slope there.
            let slack = 1e-13 + 4e-15 / (2.0 * depth).sqrt();
            for bound in [None, Some(1.0)] {
                let s = scan(&d, 0, 1, Frame::SEAT, false, false, SAMPLES, bound);
                let t = d.time(s.contact.expect("the dip"));
                assert!(
                    (t - exact).abs() <= slack,
                    "centre {centre}, depth {depth:e}, bound {bound:?}: {t} vs {exact}"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 24);
}
