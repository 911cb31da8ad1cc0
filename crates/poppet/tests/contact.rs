//! Contact location on one step's dense output: the seat reached inside a step, a departure
//! that never rises, and the cheap test that skips steps that cannot reach the seat, on free
//! fall, where the interpolant of the parabola is exact.

mod common;

use poppet::flow::{Dense, Dop853, Step};
use poppet::model::Frame;
use poppet::sim::contact::{
    acceleration_estimate, maxima, may_touch, may_touch_departing, scan, SAMPLES,
};

/// One step of `x'' = accel` from `(x, v)` over `h`, with its stepper.
fn parabola_step(accel: f64, x: f64, v: f64, h: f64) -> (Step<[f64; 2]>, Dop853<[f64; 2]>) {
    let (step, st, _) = common::one_step(&|y: &[f64; 2]| Some([y[1], accel]), [x, v], h);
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

/// A scan sees its step only: a fall that reaches the seat just after the step ends, or an
/// apex just after it, is no contact and no maximum of this step (the interpolant, exact for
/// the parabola, would find both if it were read beyond θ = 1), and the same fall over a step
/// just longer than its flight is a contact at the flight's end. Over a grid of step lengths
/// on both sides of the contact at √2 (falling from 1 at rest) and of the apex at 1 (thrown up
/// at speed 1), with and without the acceleration bound.
#[test]
fn a_scan_finds_contacts_and_maxima_inside_its_step_only() {
    let root = 2f64.sqrt();
    let mut checked = 0;
    for k in 0..100 {
        // Steps from 0.3 to 0.999 of the event's time, and from 1.001 to 1.7 times it.
        let f = if k < 50 {
            0.3 + 0.699 * k as f64 / 49.0
        } else {
            1.001 + 0.699 * (k - 50) as f64 / 49.0
        };
        for bound in [None, Some(1.0)] {
            let d = fall(1.0, 0.0, f * root);
            let s = scan(&d, 0, 1, Frame::SEAT, false, true, SAMPLES, bound);
            match s.contact {
                None => assert!(f < 1.0, "step {f} of the flight: no contact"),
                Some(th) => {
                    assert!(
                        f > 1.0 && th <= 1.0,
                        "step {f} of the flight: contact at θ {th}"
                    );
                    assert!((d.time(th) - root).abs() < 1e-12, "at {}", d.time(th));
                }
            }
            assert!(s.maxima.is_empty(), "step {f}: maxima {:?}", s.maxima);
            // Thrown up from 0.5 at speed 1: the apex at t = 1, the seat at 1 + √2.
            let d = fall(0.5, 1.0, f);
            let s = scan(&d, 0, 1, Frame::SEAT, false, true, SAMPLES, bound);
            assert_eq!(s.contact, None, "step {f}");
            match s.maxima[..] {
                [] => assert!(f < 1.0, "step {f}: no apex"),
                [th] => {
                    assert!(f > 1.0 && th <= 1.0, "step {f}: apex at θ {th}");
                    assert!((d.time(th) - 1.0).abs() < 1e-12, "apex at {}", d.time(th));
                }
                _ => panic!("step {f}: maxima {:?}", s.maxima),
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 200);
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

/// One DOP853 step over `h` of the cubic `x = (j/6) t (t - t1)(t - t2)` (state `(x, x', x'')`,
/// constant jerk `j`), leaving the seat at `t = 0`, with its dense output (exact for a cubic).
fn cubic_hop(j: f64, t1: f64, t2: f64, h: f64) -> (Step<[f64; 3]>, Dense<[f64; 3]>) {
    cubic_hop_from(Frame::SEAT, j, t1, t2, h)
}

/// [`cubic_hop`] from the stop of `frame`: the cubic is the gap, `x = b + s gap`.
fn cubic_hop_from(
    frame: Frame,
    j: f64,
    t1: f64,
    t2: f64,
    h: f64,
) -> (Step<[f64; 3]>, Dense<[f64; 3]>) {
    let s = frame.sign;
    let f = move |y: &[f64; 3]| Some([y[1], y[2], s * j]);
    let y = [frame.bound, s * j / 6.0 * t1 * t2, -s * j / 3.0 * (t1 + t2)];
    let (step, mut st, _) = common::one_step(&f, y, h);
    let d = st.dense(&f, &step).unwrap();
    (step, d)
}

#[test]
fn a_hop_caught_beyond_its_stop_while_leaving_again_is_a_contact_at_its_landing() {
    let mut checked = 0;
    for frame in [
        Frame::SEAT,
        Frame {
            sign: -1.0,
            bound: 2.0,
        },
        Frame {
            sign: -1.0,
            bound: 100.0,
        },
    ] {
        for i in 0..20 {
            for k in 0..20 {
                let t1 = 0.002 + 0.04 * i as f64 / 19.0;
                let t2 = 0.126 + 0.05 * k as f64 / 19.0;
                // The deepest point, the larger root of 3t² - 2(t1 + t2)t + t1 t2.
                let deepest = ((t1 + t2) + ((t1 + t2).powi(2) - 3.0 * t1 * t2).sqrt()) / 3.0;
                if deepest >= 0.125 {
                    continue;
                }
                let j = 1.0;
                let (step, d) = cubic_hop_from(frame, j, t1, t2, 1.0);
                assert!(frame.gap(d.eval(0.125)[0]) < 0.0 && frame.sign * d.eval(0.125)[1] > 0.0);
                for bound in [None, Some(acceleration_estimate(&step, 1))] {
                    let sc = scan(&d, 0, 1, frame, true, false, SAMPLES, bound);
                    let t = d.time(sc.contact.expect("the hop"));
                    // To the position's rounding (a few ulps of the stop and of the cubic's
                    // terms) over the gap's slope at t1.
                    let slope = j / 6.0 * t1 * (t2 - t1);
                    let slack = 64.0 * f64::EPSILON * ((frame.bound + j / 6.0) / slope + t1);
                    assert!(
                        (t - t1).abs() <= slack,
                        "{frame:?}, t1 {t1}, t2 {t2}, bound {bound:?}: contact at {t}"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked >= 600, "{checked} cases");
}

#[test]
fn a_hop_under_large_accelerations_is_found_with_the_steps_acceleration_estimate() {
    // Leaving the seat at speed j t1 t2 / 6, the cubic falls back to it at t1 and rises
    // through it again at t2, before the first of the eight samples: both ends of every
    // sub-interval up to the first sample lie above the seat, so only halving with a bound
    // on x'' finds the hop. The bound comes from the step's ends (DOP853 has no other), and
    // the accelerations here are 1e2 to 1e5 (j chosen so that x'' starts at -g): a bound of
    // order one would stop halving long before the hop is resolved (when g t1 > t2). The
    // long steps check that the bound is scaled to the normalised time as h²: one scaled as
    // h is larger for steps below about 1, and at 1000 smaller by more than the estimate's
    // margin (at 10 the margin still covers it).
    let mut checked = 0;
    for h in [1e-2, 1.0, 10.0, 1e3] {
        for g in [1e2, 1e3, 1e5] {
            for ratio in [0.01, 0.1, 0.5] {
                for frac in [0.3, 0.6, 0.9] {
                    let t2 = frac * h / SAMPLES as f64;
                    let t1 = ratio * t2;
                    if g * t1 < 10.0 * t2 {
                        continue;
                    }
                    let j = 3.0 * g / (t1 + t2);
                    let (step, d) = cubic_hop(j, t1, t2, h);
                    assert!(d.eval(1.0 / SAMPLES as f64)[0] > 0.0);
                    let a = acceleration_estimate(&step, 1);
                    let a_max = g.max((j * h - g).abs());
                    assert!(a >= a_max, "the estimate {a} bounds |x''| <= {a_max}");
                    let s = scan(&d, 0, 1, Frame::SEAT, true, false, SAMPLES, Some(a));
                    let t = d.time(s.contact.expect("the hop"));
                    // The root to the interpolant's rounding: the cubic's terms over the step,
                    // a few ulps of its largest value, over the slope at t1.
                    let x_big = j / 6.0 * h * h * h;
                    let slope = j / 6.0 * t1 * (t2 - t1);
                    let slack = 64.0 * f64::EPSILON * (x_big / slope + t1);
                    assert!(
                        (t - t1).abs() <= slack,
                        "h {h}, g {g}, t1/t2 {ratio}, t2 {t2}: {t} vs {t1} (slack {slack:e})"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked >= 30, "{checked} cases");
}

/// The velocity-only search for maxima, used on steps that cannot touch the seat, finds what
/// the full scan finds: the apex of a throw over a grid of step lengths on both sides of it
/// (the apex at t = 1 exactly), and the two maxima of one step along the quartic
/// x = 4 - (u² - 1/2)², u = t - 3/2 (at u = ±√(1/2); the interpolant of a quartic is exact),
/// for sample counts from 8 to 200.
#[test]
fn maxima_of_a_step_above_the_seat_are_those_the_scan_finds() {
    for k in 0..100 {
        let f = 0.3 + 1.4 * k as f64 / 99.0;
        let d = fall(0.5, 1.0, f);
        let s = scan(&d, 0, 1, Frame::SEAT, false, true, SAMPLES, Some(1.0));
        let m = maxima(&d, 1, Frame::SEAT, SAMPLES);
        assert_eq!(m, s.maxima, "step {f}");
        assert_eq!(m.len(), usize::from(f > 1.0), "step {f}");
        for th in m {
            assert!((d.time(th) - 1.0).abs() < 1e-12, "apex at {}", d.time(th));
        }
    }
    // (x, v, t) with x'' = 2 - 12 u²: over 0 <= t <= 3, x >= 15/16.
    let quartic = |y: &[f64; 3]| Some([y[1], 2.0 - 12.0 * (y[2] - 1.5).powi(2), 1.0]);
    let (step, mut st, _) = common::one_step(&quartic, [0.9375, 10.5, 0.0], 3.0);
    let d = st.dense(&quartic, &step).unwrap();
    for samples in [8, 20, 65, 200] {
        let s = scan(&d, 0, 1, Frame::SEAT, false, true, samples, None);
        let m = maxima(&d, 1, Frame::SEAT, samples);
        assert_eq!(s.contact, None);
        assert_eq!(m, s.maxima, "{samples} samples");
        assert_eq!(m.len(), 2, "{samples} samples: {m:?}");
        for (th, sign) in m.iter().zip([-1.0, 1.0]) {
            let t = d.time(*th);
            let want = 1.5 + sign * 0.5f64.sqrt();
            assert!((t - want).abs() < 1e-9, "{samples} samples: maximum at {t}");
        }
    }
}

/// A step departing from a stop is cleared without a scan only where it cannot come back to
/// the stop inside the step: throws from the seat and from a lift stop (constant
/// acceleration back to the stop, returning at 2v/g) and cubic hops (returning at t1), over
/// grids of speeds and of step lengths from a twentieth of the flight to three flights, with
/// the acceleration bound the simulator takes from the step's ends. A departure at rest is
/// never cleared.
#[test]
fn a_departing_step_is_cleared_only_where_it_cannot_come_back() {
    let lift = Frame {
        sign: -1.0,
        bound: 2.0,
    };
    let (mut cleared, mut short, mut checked) = (0, 0, 0);
    let mut check = |step: &Step<[f64; 3]>, frame: Frame, back: f64, h: f64| {
        let clear = !may_touch_departing(step, 0, 1, frame, acceleration_estimate(step, 1));
        assert!(
            !clear || back > h,
            "{frame:?}: cleared a step of {h} that comes back at {back}"
        );
        if h < back {
            short += 1;
            cleared += usize::from(clear);
        }
        checked += 1;
    };
    for frame in [Frame::SEAT, lift] {
        let s = frame.sign;
        for i in 0..20 {
            let v = 0.01 * 100f64.powf(i as f64 / 19.0);
            let g = 0.5 + i as f64 / 7.0;
            for k in 0..30 {
                let back = 2.0 * v / g;
                let h = back * (0.05 + 2.95 * k as f64 / 29.0);
                // x'' = -s g from the stop at speed s v (and a constant third component).
                let f = move |y: &[f64; 3]| Some([y[1], -s * g, 0.0]);
                let (step, _, _) = common::one_step(&f, [frame.bound, s * v, 0.0], h);
                check(&step, frame, back, h);
            }
        }
        for i in 0..15 {
            for k in 0..30 {
                let t1 = 0.01 + 0.2 * i as f64 / 14.0;
                let h = t1 * (0.05 + 2.95 * k as f64 / 29.0);
                let (step, _) = cubic_hop_from(frame, 1.0, t1, 2.0 * t1 + 0.1, h);
                check(&step, frame, t1, h);
            }
        }
        // Leaving at rest, pushed away: never cleared (the scan looks at the step).
        for h in [1e-3, 0.1, 10.0] {
            let f = move |y: &[f64; 3]| Some([y[1], s, 0.0]);
            let (step, _, _) = common::one_step(&f, [frame.bound, 0.0, 0.0], h);
            assert!(may_touch_departing(
                &step,
                0,
                1,
                frame,
                acceleration_estimate(&step, 1)
            ));
        }
    }
    assert!(checked >= 2000, "{checked} cases");
    // Not vacuous: most steps shorter than their flight are cleared.
    assert!(
        2 * cleared >= short,
        "{cleared} of {short} short steps cleared"
    );
}
