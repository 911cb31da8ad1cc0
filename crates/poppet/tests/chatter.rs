//! The chatter map against resolved chatter over a grid of post-impact states of the valve
//! (both sides of where the map takes over, seat forces from nearly zero to large), and
//! against the closed-form accumulation time of the bouncing ball.

#[macro_use]
mod common;

use poppet::ball::BouncingBall;
use poppet::model::{ImpactingSystem, VectorField};
use poppet::sim::chatter::{cubic_sum, sum, Outcome, SeriesMemory};
use poppet::sim::{ChatterMode, ChatterSamples, Event, Recorder, Sampling, SimOptions, Simulator};
use poppet::valve::{Valve, ValveParams};

fn valve(q: f64, delta: f64) -> Valve {
    Valve::new(ValveParams {
        q,
        delta,
        ..ValveParams::default()
    })
    .unwrap()
}

/// The first sticking time from the post-impact state `y`, every impact resolved down to
/// velocity 1e-13 at `rtol`, with the geometric tail of flights below that speed added (the
/// simulator reports it as the stick's error; with the force constant over a tail that
/// short, it is exact to a relative 1e-8). None when the sequence ends in a release.
fn resolved_stick(m: &Valve, y: [f64; 3], rtol: f64) -> Option<(f64, f64)> {
    resolved(m, y, rtol).0
}

/// The events of chatter resolved from `y`: every impact down to velocity 1e-13 at `rtol`.
fn resolved_run(m: &Valve, y: [f64; 3], rtol: f64) -> Recorder<3> {
    let mut o = SimOptions::at_tolerance(rtol);
    o.chatter = ChatterMode::Resolve;
    o.velocity_floor = 1e-13;
    o.maxima = false;
    let mut rec = Recorder::default();
    Simulator::new(m, o)
        .unwrap()
        .run(0.0, y, 5.0, &mut rec)
        .unwrap();
    rec
}

/// [`resolved_stick`] with the times of the impacts before it.
fn resolved(m: &Valve, y: [f64; 3], rtol: f64) -> (Option<(f64, f64)>, Vec<f64>) {
    let rec = resolved_run(m, y, rtol);
    let stick = rec.events.iter().find_map(|e| match e {
        Event::Stick { t, error, .. } => Some((*t + error, *error)),
        _ => None,
    });
    let until = stick.map_or(f64::INFINITY, |s| s.0);
    let impacts = rec
        .impacts()
        .iter()
        .map(|i| i.0)
        .filter(|&t| t < until)
        .collect();
    (stick, impacts)
}

/// Post-impact states (0, v, p) with the seat force from nearly zero to large: p below δ.
fn states(delta: f64, speeds: &[f64]) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for gap in [0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 4.0] {
        for &v in speeds {
            out.push([0.0, v, delta - gap]);
        }
    }
    out
}

/// Checks one summed accumulation time against resolved chatter; returns whether it was
/// checked (a complete sequence whose reference converged).
fn agrees(m: &Valve, y: [f64; 3], t: f64, error: f64, what: &str) -> bool {
    let (Some((r14, tail)), Some((r13, _))) =
        (resolved_stick(m, y, 1e-14), resolved_stick(m, y, 1e-13))
    else {
        panic!("{what} from {y:?}: the map summed to sticking, resolved chatter did not stick");
    };
    // The reference's own error: its change from rtol 1e-13, and a hundredth of the tail
    // it adds in closed form.
    let reference = (r14 - r13).abs() + 0.01 * tail;
    assert!(
        (t - r14).abs() <= error + reference,
        "{what} from {y:?}: {t} vs resolved {r14}: {:e} > {error:e} + {reference:e}",
        (t - r14).abs()
    );
    true
}

/// The pressure where resolved chatter accumulates: at its stick (impacts resolved down to
/// velocity 1e-13 at `rtol`) plus the rise over the tail it adds in closed form, at the rate
/// β q it has on the seat (y3' = β (q - y1 √y3) with y1 = 0). With the accumulation time.
fn resolved_pressure(m: &Valve, y: [f64; 3], rtol: f64) -> Option<(f64, f64)> {
    resolved_run(m, y, rtol)
        .events
        .iter()
        .find_map(|e| match e {
            Event::Stick { t, y, error } => Some((t + error, y[2] + m.p.beta * m.p.q * error)),
            _ => None,
        })
}

/// The state the cubic map hands back at the accumulation (its tail extrapolated from its last
/// flights) against resolved chatter over the grid of the test below: on the seat at rest,
/// with the pressure of resolved chatter there to within what the map's time error moves it
/// (β q times the estimate), what the map's expansion of the pressure leaves out (its third
/// derivative over a flight, -β A √y3 to leading order, times τ³/6, summed over the geometric
/// sequence of flights, allowed twice), the reference's own change from rtol 1e-13, and the
/// rounding of the pressure's increments added flight by flight (some 60 flights resolved,
/// half an ulp each).
#[test]
fn the_cubic_maps_state_at_accumulation_agrees_with_resolved_chatter() {
    let speeds = [1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 1e-7];
    let mut checked = 0;
    for delta in [10.0, 20.0, 40.0] {
        let m = valve(0.1, delta);
        let rate = m.p.beta * m.p.q;
        for y in states(delta, &speeds) {
            let (outcome, _) = cubic_sum(&m, 0.0, &y, 1e-11);
            let Outcome::Complete { y: at, error, .. } = outcome else {
                continue;
            };
            let (Some((_, p14)), Some((_, p13))) = (
                resolved_pressure(&m, y, 1e-14),
                resolved_pressure(&m, y, 1e-13),
            ) else {
                panic!("{y:?}: the map summed to sticking, resolved chatter did not stick");
            };
            let (a, r) = (m.rhs(&y)[1], m.p.r);
            let tau = 2.0 * y[1] / -a;
            let third = m.p.beta * a.abs() * y[2].sqrt() * tau.powi(3) / 6.0 / (1.0 - r.powi(3));
            let allowed =
                rate * error + 2.0 * third + (p14 - p13).abs() + 64.0 * f64::EPSILON * p14;
            assert!(
                (at[2] - p14).abs() <= allowed,
                "{y:?}: pressure {} vs resolved {p14}: {:e} > {allowed:e}",
                at[2],
                (at[2] - p14).abs()
            );
            checked += 1;
        }
    }
    assert!(checked >= 80, "checked {checked}");
}

#[test]
fn the_cubic_map_agrees_with_resolved_chatter_within_its_estimate_over_a_grid() {
    // Speeds from where the map never applies (1e-3) to well inside it (1e-7).
    let speeds = [1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 1e-7];
    let (mut checked, mut refused) = (0, 0);
    for delta in [10.0, 20.0, 40.0] {
        let m = valve(0.1, delta);
        for y in states(delta, &speeds) {
            for tol in [1e-9, 1e-11] {
                let (outcome, estimate) = cubic_sum(&m, 0.0, &y, tol);
                match outcome {
                    Outcome::Complete {
                        t, error, y: at, ..
                    } => {
                        assert!(
                            error <= tol && estimate <= tol,
                            "{y:?}: {error:e} {estimate:e}"
                        );
                        assert!(error > 0.0, "{y:?}: an estimate of zero");
                        assert_eq!([at[0], at[1]], [0.0, 0.0]);
                        assert!(
                            m.seat_force(&at) < 0.0,
                            "{y:?}: sticks where the seat lets go"
                        );
                        if agrees(&m, y, t, error, "cubic map") {
                            checked += 1;
                        }
                    }
                    Outcome::NotApplicable => refused += 1,
                    Outcome::Incomplete { .. } => {}
                }
            }
        }
    }
    // Neither vacuous nor always refusing: both sides of the take-over are on the grid.
    assert!(checked >= 150, "checked {checked}");
    assert!(refused >= 60, "refused {refused}");
}

#[test]
fn series_flights_and_the_cubic_map_agree_with_resolved_chatter_over_a_grid() {
    // From fast first impacts (0.3) through the series flights to the cubic map.
    let speeds = [0.3, 0.1, 0.05, 3e-2, 1e-2, 5e-3, 3e-3, 1e-3];
    let (mut checked, mut other) = (0, 0);
    for (q, delta) in [
        (0.01, 10.0),
        (0.01, 20.0),
        (0.01, 40.0),
        (0.1, 20.0),
        (0.1, 40.0),
    ] {
        let m = valve(q, delta);
        for y in states(delta, &speeds) {
            // A fresh memory: what one state taught about the orders must not refuse the
            // next state's flights.
            let mut memory = SeriesMemory::default();
            let mut impacts = Vec::new();
            let outcome = sum(&m, 0.0, &y, 1e-11, &mut memory, &mut |t, before, after| {
                impacts.push((t, *before, *after))
            });
            // Every impact reported individually obeys the law at the seat, at the time of
            // the resolved run's impact (within the error estimates so far).
            let (stick, times) = resolved(&m, y, 1e-14);
            let mut so_far = 0.0;
            for (k, (t, before, after)) in impacts.iter().enumerate() {
                assert_eq!(before[0], 0.0);
                assert!(before[1] < 0.0);
                assert_eq!(*after, m.impact(before));
                so_far = 1e-11f64.min(so_far + 1e-11 / ((k + 1) * (k + 2)) as f64);
                assert!(
                    (t - times[k]).abs() <= so_far + 1e-12,
                    "{y:?}: impact {k} at {t}, resolved {}",
                    times[k]
                );
            }
            match outcome {
                Outcome::Complete { t, error, .. } => {
                    assert!(error <= 1e-11 && error > 0.0, "{y:?}: {error:e}");
                    if agrees(&m, y, t, error, "series + cubic map") {
                        checked += 1;
                    }
                }
                // Where the first flight is short (0.1 at constant acceleration; the series
                // took flights up to 0.28 in case b) and the resolved sequence sticks within
                // 1.5 times its constant-acceleration accumulation time (it does not lift
                // off first), the series and the map sum it: it is not handed back to the
                // integrator.
                _ if {
                    let first = 2.0 * y[1] / -m.rhs(&y)[1];
                    first <= 0.1 && stick.is_some_and(|s| s.0 <= 1.5 * first / (1.0 - m.p.r))
                } =>
                {
                    panic!("{y:?}: {outcome:?}, but resolved chatter sticks")
                }
                _ => other += 1,
            }
        }
    }
    assert!(checked >= 100, "checked {checked}, other {other}");
}

#[test]
fn the_cubic_map_gives_the_balls_closed_form_accumulation_time() {
    // Constant gravity: the flights are exactly parabolic, the sequence exactly geometric,
    // so the map's time is the closed form to rounding, for every speed and restitution.
    for r in [0.3, 0.6, 0.8, 0.95] {
        for g in [1.0, 9.81, 100.0] {
            let ball = BouncingBall::new(g, r).unwrap();
            for v in [1e-7, 1e-5, 1e-3, 0.1, 1.0] {
                let (outcome, _) = cubic_sum(&ball, 2.0, &[0.0, v], 1e-11);
                let Outcome::Complete { t, y, .. } = outcome else {
                    panic!("r {r}, g {g}, v {v}: {outcome:?}");
                };
                let exact = 2.0 + 2.0 * v / g / (1.0 - r);
                assert!(
                    (t - exact).abs() <= 1e-14 * exact,
                    "r {r}, g {g}, v {v}: {t} vs {exact}"
                );
                assert_eq!(y, [0.0, 0.0]);
            }
        }
    }
}

#[test]
fn the_cubic_maps_estimate_is_its_leading_truncation_term() {
    // The estimate is S τ⁴/(24 v) for the first flight plus the shift S τ⁴/(6 v (1 - r)) of
    // the later ones, summed over the sequence (1/(1 - r³)), with S the fourth time
    // derivative of the position. The map estimates S from the change of the jerk over the
    // first flight; here S comes exactly from the model's Taylor series (24 c₄) and τ from
    // the cubic root, and the two must agree to the difference quotient's accuracy (a
    // relative O(τ)).
    let mut compared = 0;
    for delta in [10.0, 20.0, 40.0] {
        let m = valve(0.1, delta);
        let r = m.p.r;
        for gap in [0.5, 1.0, 2.0, 4.0] {
            for k in 0..12 {
                let v = 1e-6 * 10f64.powf(3.0 * k as f64 / 11.0);
                let y = [0.0, v, delta - gap];
                let (_, estimate) = cubic_sum(&m, 0.0, &y, 1e-11);
                let mut c = [[0.0; 3]; 7];
                assert!(m.taylor(&y, &mut c));
                let (a, j) = (2.0 * c[2][0], 6.0 * c[3][0]);
                let disc = 0.25 * a * a - 4.0 * (j / 6.0) * v;
                let tau = 2.0 * v / (-0.5 * a + disc.sqrt());
                let s = (24.0 * c[4][0]).abs();
                let exact = s * tau.powi(4) * (1.0 / (24.0 * v) + 1.0 / (6.0 * v * (1.0 - r)))
                    / (1.0 - r.powi(3));
                // The difference quotient (J(τ) - J(0))/τ is S + S' τ/2 + O(τ²): a relative
                // deviation of (120 c₅ / 24 c₄) τ/2 to first order, allowed twice over.
                let first_order = (2.5 * c[5][0] / c[4][0] * tau).abs();
                assert!(
                    (estimate / exact - 1.0).abs() <= 2.0 * first_order + 1e-9,
                    "{y:?}: estimate {estimate:e}, from the series {exact:e}"
                );
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 144);
}

/// A sequence that the series flights end (a plastic impact, r = 0) reports the error of its
/// one flight: positive, within the tolerance, and bounding the distance of the impact from
/// the resolved run's.
#[test]
fn a_sequence_ended_by_series_flights_reports_their_error() {
    let tol = 1e-11;
    let speeds = [0.3, 0.1, 3e-2, 1e-2, 3e-3, 1e-3];
    let mut checked = 0;
    for (q, delta) in [(0.01, 10.0), (0.1, 20.0), (0.1, 40.0)] {
        let m = Valve::new(ValveParams {
            q,
            delta,
            r: 0.0,
            ..ValveParams::default()
        })
        .unwrap();
        for y in states(delta, &speeds) {
            let mut memory = SeriesMemory::default();
            let mut impacts = Vec::new();
            let outcome = sum(&m, 0.0, &y, tol, &mut memory, &mut |t, _, after| {
                impacts.push((t, *after))
            });
            let Outcome::Incomplete {
                t, error, y: at, ..
            } = outcome
            else {
                // A first flight too long for the series is the integrator's.
                assert!(
                    matches!(outcome, Outcome::NotApplicable),
                    "{y:?}: {outcome:?}"
                );
                continue;
            };
            assert_eq!(impacts.len(), 1, "{y:?}: one plastic impact");
            assert_eq!((impacts[0].0, at[1]), (t, 0.0));
            assert!(error > 0.0 && error <= tol, "{y:?}: {error:e}");
            // The resolved run sticks at its plastic impact (or lifts off again after it).
            let (stick, times) = resolved(&m, y, 1e-14);
            let reference = times.first().copied().or(stick.map(|s| s.0)).unwrap();
            assert!(
                (t - reference).abs() <= error + 1e-13,
                "{y:?}: {t} vs resolved {reference}: {:e} > {error:e}",
                (t - reference).abs()
            );
            checked += 1;
        }
    }
    // Of the 144 states, those whose first flight the series takes (79 of them).
    assert!(checked >= 60, "checked {checked}");
}

/// A ball on a seat under a gravity that fades as -w (2 - w) with the time w left until it
/// is gone (w' = -1; the gravity s² - 1 of a clock s = 1 - w, written without cancellation),
/// so a chatter sequence started near w = 0 does not accumulate. The position over a flight is
/// an exact quartic in the flight time, so the impacts have an exact reference.
#[derive(Debug, Clone, Copy)]
struct FadingGravity {
    r: f64,
    /// Whether the model offers its (exact, quartic) Taylor series to the chatter map.
    series: bool,
}

no_parameters!(FadingGravity);

impl VectorField<3> for FadingGravity {
    fn name(&self) -> &'static str {
        "fading-gravity"
    }
    fn state_names(&self) -> [&'static str; 3] {
        ["x", "v", "w"]
    }
    fn rhs(&self, y: &[f64; 3]) -> [f64; 3] {
        [y[1], -y[2] * (2.0 - y[2]), -1.0]
    }
    fn jacobian(&self, y: &[f64; 3]) -> [[f64; 3]; 3] {
        [[0.0, 1.0, 0.0], [0.0, 0.0, 2.0 * y[2] - 2.0], [0.0; 3]]
    }
}

impl ImpactingSystem<3> for FadingGravity {
    const POS: usize = 0;
    const VEL: usize = 1;
    fn impact(&self, y: &[f64; 3]) -> [f64; 3] {
        common::seat_impact(self.r, y)
    }
    fn impact_jacobian(&self, _y: &[f64; 3]) -> [[f64; 3]; 3] {
        common::seat_impact_jacobian(self.r)
    }
    fn stuck_rhs(&self, _y: &[f64; 3]) -> [f64; 3] {
        [0.0, 0.0, -1.0]
    }
    fn taylor<const K: usize>(&self, y: &[f64; 3], c: &mut [[f64; 3]; K]) -> bool {
        // x = x0 + v τ - w(2 - w) τ²/2 + (1 - w) τ³/3 + τ⁴/12, v its derivative, w - τ.
        if !self.series || K < 5 {
            return false;
        }
        let [x, v, w] = *y;
        let g = w * (2.0 - w);
        *c = [[0.0; 3]; K];
        c[0] = [x, v, w];
        c[1] = [v, -g, -1.0];
        c[2] = [-g / 2.0, 1.0 - w, 0.0];
        c[3] = [(1.0 - w) / 3.0, 1.0 / 3.0, 0.0];
        c[4] = [1.0 / 12.0, 0.0, 0.0];
        true
    }
}

/// The exact impacts of [`FadingGravity`] from the post-impact speed `v` at time left `w`, as
/// (time, post-impact speed), up to the `n`-th, and the accumulation time if the speeds fall
/// below 1e-17 of `v` first (the flights left are then below rounding). Over a flight of length
/// τ the position is vτ - w(2 - w)τ²/2 + (1 - w)τ³/3 + τ⁴/12; its first positive root is bracketed on
/// a grid and bisected to rounding. A flight that does not return (the gravity gone) ends the
/// list with no accumulation.
fn fading_impacts(r: f64, v0: f64, mut w: f64, n: usize) -> (Vec<(f64, f64)>, Option<f64>) {
    let mut out = Vec::new();
    let (mut t, mut v) = (0.0, v0);
    while out.len() < n {
        if v < 1e-17 * v0 {
            return (out, Some(t));
        }
        let a = -w * (2.0 - w);
        let q = |tau: f64| v + a * tau / 2.0 + (1.0 - w) * tau * tau / 3.0 + tau.powi(3) / 12.0;
        // The parabolic flight time 2v/|a|, in sixteenths, for a bracket.
        let dt = 2.0 * v / (-a).max(1e-300) / 16.0;
        let Some(k) = (1..=1024).find(|&k| q(dt * k as f64) <= 0.0) else {
            return (out, None);
        };
        let (mut lo, mut hi) = (dt * (k - 1) as f64, dt * k as f64);
        loop {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if q(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let tau = 0.5 * (lo + hi);
        let back = v + a * tau + (1.0 - w) * tau * tau + tau.powi(3) / 3.0;
        t += tau;
        w -= tau;
        v = -r * back;
        out.push((t, v));
    }
    (out, None)
}

/// Chatter summed under a seat force that fades away, over a grid of post-impact states on
/// both sides of where the sequence stops accumulating: complete sequences accumulate where
/// the exact impacts do, and incomplete ones hand back at the time and speed of the exact
/// impact they stop at, with a positive error.
#[test]
fn chatter_under_a_fading_seat_force_matches_its_exact_impacts() {
    let r = 0.95;
    let m = FadingGravity { r, series: false };
    let (mut complete, mut incomplete, mut sharp) = (0, 0, 0);
    for u in [1e-4, 2e-4, 3e-4] {
        for k in 0..100 {
            // v = x u²: the sequence accumulates for x below about 0.03 and the cubic map
            // stops applying at about 0.05.
            let x = 0.005 * 12f64.powf(k as f64 / 99.0);
            let v = x * u * u;
            let mut memory = SeriesMemory::default();
            let outcome = sum(&m, 0.0, &[0.0, v, u], 1e-10, &mut memory, &mut |_, _, _| {
                panic!("no series flights: the model has no Taylor series")
            });
            match outcome {
                Outcome::NotApplicable => {}
                Outcome::Complete {
                    t,
                    y,
                    error,
                    impacts,
                    ..
                } => {
                    // At rest on the seat, the clock moved on by the whole sequence, the
                    // tail included (summed, the tail is still a time, and the clock's rate
                    // is exactly -1): to the rounding of one subtraction from u and one
                    // addition to the elapsed time per flight, and of the tail's
                    // extrapolation, a weighted sum of the last three flights whose weights
                    // add up to about 5e3 in size at r = 0.95 (each flight shorter than u).
                    assert_eq!((y[0], y[1]), (0.0, 0.0));
                    let rounding = 2.0 * (impacts + 1) as f64 * f64::EPSILON * u
                        + 2.0 * 5e3 * f64::EPSILON * u;
                    assert!(
                        (y[2] - (u - t)).abs() <= rounding,
                        "x {x}, u {u}: the clock {} against {}",
                        y[2],
                        u - t
                    );
                    let (_, exact) = fading_impacts(r, v, u, usize::MAX);
                    let exact = exact.unwrap_or_else(|| panic!("x {x}, u {u}: no accumulation"));
                    assert!(
                        (t - exact).abs() <= error,
                        "x {x}, u {u}: {t} vs exact {exact}, error {error:e}"
                    );
                    // Where the force fades the most within the sequence, the error carried
                    // along the flights is the true one to first order and the reported
                    // error (twice it) is sharp: within 2.2 times the true error. Signs
                    // wrong in the propagation (the field at the impact, say) give 4 times
                    // or more.
                    if x >= 0.015 {
                        assert!(
                            error <= 2.2 * (t - exact).abs(),
                            "x {x}, u {u}: error {error:e} against a true {:e}",
                            (t - exact).abs()
                        );
                        sharp += 1;
                    }
                    complete += 1;
                }
                Outcome::Incomplete {
                    t,
                    y,
                    impacts,
                    error,
                    ..
                } => {
                    assert!(
                        impacts > 0 && error > 0.0,
                        "x {x}, u {u}: {impacts}, {error:e}"
                    );
                    let (exact, _) = fading_impacts(r, v, u, impacts as usize);
                    assert_eq!(exact.len() as u64, impacts, "x {x}, u {u}");
                    let (te, ve) = exact[exact.len() - 1];
                    assert!(
                        (t - te).abs() <= error,
                        "x {x}, u {u}: {t} vs exact {te}, error {error:e}"
                    );
                    assert!(
                        (y[1] / ve - 1.0).abs() < 1e-4,
                        "x {x}, u {u}: {} vs {ve}",
                        y[1]
                    );
                    assert!(
                        (y[2] - (u - t)).abs() <= 1e-15 * u,
                        "the clock: {:e} of u, x {x}, u {u}, {impacts} impacts",
                        (y[2] - (u - t)).abs() / u
                    );
                    incomplete += 1;
                }
            }
        }
    }
    // 210 complete (78 of them with x >= 0.015) and 24 incomplete sequences of the 300.
    assert!(
        complete >= 150 && incomplete >= 20 && sharp >= 50,
        "{complete}, {incomplete}, {sharp}"
    );
}

/// Flights solved from an exact series are exact to rounding. The fading gravity's series is a
/// quartic (nothing truncated), so the series flights take a sequence until the cubic map
/// applies, and each impact they report must lie on the exact one within a few ulps per
/// flight so far, in time and in speed. Halley's iteration stops after a correction below 1e-6
/// of the root, which leaves an error below rounding only because it converges cubically:
/// a wrong derivative in it (quadratic convergence) leaves about 1e-12.
#[test]
fn series_flights_of_an_exact_series_land_on_the_exact_impacts() {
    let (mut flights, mut compared) = (0, 0);
    for r in [0.8, 0.95] {
        let m = FadingGravity { r, series: true };
        for u in [0.3, 0.6, 0.9] {
            for k in 0..40 {
                let v = 1e-4 * 300f64.powf(k as f64 / 39.0);
                let mut memory = SeriesMemory::default();
                let mut impacts = Vec::new();
                sum(
                    &m,
                    0.0,
                    &[0.0, v, u],
                    1e-10,
                    &mut memory,
                    &mut |t, _, after| impacts.push((t, after[1])),
                );
                let (exact, _) = fading_impacts(r, v, u, impacts.len());
                assert_eq!(exact.len(), impacts.len(), "r {r}, u {u}, v {v}");
                for (n, (&(t, s), &(te, se))) in impacts.iter().zip(&exact).enumerate() {
                    if te > 0.5 * u {
                        // Past the middle the gravity fades toward zero and the flights
                        // grow ill-conditioned (their speed's condition number ~ 1/gravity).
                        break;
                    }
                    compared += 1;
                    let ulps = 8.0 * (n + 1) as f64 * f64::EPSILON;
                    assert!(
                        (t - te).abs() <= ulps * te && (s - se).abs() <= ulps * se,
                        "r {r}, u {u}, v {v}, impact {n}: ({t}, {s}) against ({te}, {se})"
                    );
                }
                flights += impacts.len();
            }
        }
    }
    // 7998 series flights, 6887 of them compared.
    assert!(
        flights >= 1000 && compared >= 500,
        "{flights} series flights, {compared} compared"
    );
}

/// The simulator under a fading seat force reports every impact: those it integrates, and
/// those of the chatter sequences it sums, complete or not. The totals are the exact
/// sequence's, and each sequence ends at the time of its exact impact or accumulation.
#[test]
fn a_run_under_a_fading_seat_force_reports_every_impact_of_its_chatter() {
    let r = 0.95;
    let m = FadingGravity { r, series: false };
    let mut incomplete = 0;
    for u in [1e-4, 3e-4] {
        for k in 0..40 {
            let x = 0.01 * 5f64.powf(k as f64 / 39.0);
            let v = x * u * u;
            let mut o = SimOptions::at_tolerance(1e-12);
            o.chatter = ChatterMode::Sum { tol: 1e-10 };
            // Every contact an impact, however slow (the speeds are of order 1e-10).
            (o.velocity_floor, o.graze_velocity) = (1e-30, 1e-30);
            o.maxima = false;
            let mut rec = Recorder::default();
            let stats = Simulator::new(&m, o)
                .unwrap()
                .run(0.0, [0.0, v, u], 3.0 * u, &mut rec)
                .unwrap();
            let (exact, accumulation) = fading_impacts(r, v, u, usize::MAX);
            let (mut n, mut summed) = (0, false);
            for e in &rec.events {
                match *e {
                    Event::Impact { t, .. } => {
                        n += 1;
                        // Impacts after a summed sequence carry its error on.
                        let te = exact[n - 1].0;
                        assert!(
                            summed || (t - te).abs() <= 1e-9 * te,
                            "x {x}, u {u}: impact {n} at {t}, exact {te}"
                        );
                    }
                    Event::Chatter {
                        t_end,
                        impacts,
                        complete,
                        error,
                        ..
                    } => {
                        assert!(impacts > 0, "x {x}, u {u}: a sequence of no impacts");
                        n += impacts as usize;
                        summed = true;
                        let te = if complete {
                            accumulation.expect("a complete sequence accumulates")
                        } else {
                            incomplete += 1;
                            exact[n - 1].0
                        };
                        assert!(
                            (t_end - te).abs() <= error,
                            "x {x}, u {u}: chatter to {t_end} vs exact {te}, error {error:e}"
                        );
                    }
                    _ => {}
                }
            }
            if accumulation.is_none() {
                let before_end = exact.iter().filter(|i| i.0 <= 3.0 * u).count();
                assert_eq!(n, before_end, "x {x}, u {u}: every impact");
            }
            assert_eq!(
                (stats.impacts + stats.impacts_summed) as usize,
                n,
                "x {x}, u {u}: the run's counts"
            );
        }
    }
    assert!(incomplete >= 10, "incomplete sequences: {incomplete}");
}

#[test]
fn samples_over_a_summed_sequence_lie_on_the_seat_on_the_line_to_its_accumulation() {
    // Sampled on a grid in the compact form, a valve leaving the seat slowly lands once (at
    // t0, state ya after the impact) and the map sums the rest of the sequence to its
    // accumulation (tb, yb). The samples in between lie on the seat at rest with the pressure interpolated on the
    // straight line from ya to yb, whose slope is the mean of y3' = β (q − y1 √y3) over the
    // sequence: positive and at most β q. Every sequence reported has impacts in it. A run
    // that ends inside the sequence ends its samples with one at its end time, its end state
    // (the flights up to the end time taken one by one).
    // Cases where the map takes over only at a later impact (a sample in the window off the
    // seat), and those with no impact or a sequence that does not accumulate, are counted
    // apart.
    let speeds = [0.05, 3e-2, 1e-2, 5e-3, 3e-3, 1e-3];
    let (mut checked, mut later, mut other, mut samples) = (0, 0, 0, 0);
    for (q, delta) in [
        (0.01, 10.0),
        (0.01, 40.0),
        (0.1, 20.0),
        (0.1, 40.0),
        (1.0, 20.0),
    ] {
        let m = valve(q, delta);
        let beta = m.p.beta;
        for y in states(delta, &speeds) {
            let first = 2.0 * y[1] / -m.rhs(&y)[1];
            let mut o = SimOptions::at_tolerance(1e-12);
            o.sampling = Sampling::Every(first / 40.0);
            o.chatter_samples = ChatterSamples::Seat;
            let mut rec = Recorder::default();
            Simulator::new(&m, o)
                .unwrap()
                .run(0.0, y, 30.0 * first, &mut rec)
                .unwrap();
            // A sequence is reported only with impacts in it.
            for e in &rec.events {
                if let Event::Chatter {
                    t_start,
                    t_end,
                    impacts,
                    ..
                } = e
                {
                    assert!(*impacts > 0 && t_end > t_start, "{y:?}: {e:?}");
                }
            }
            let Some((t0, ya)) = rec.events.iter().find_map(|e| match e {
                Event::Impact { t, after, .. } => Some((*t, *after)),
                _ => None,
            }) else {
                other += 1;
                continue;
            };
            let Some((tb, yb)) = rec.events.iter().find_map(|e| match e {
                Event::Chatter {
                    t_end,
                    y,
                    complete: true,
                    ..
                } => Some((*t_end, *y)),
                _ => None,
            }) else {
                other += 1;
                continue;
            };
            let window: Vec<_> = rec
                .samples
                .iter()
                .filter(|(t, _)| *t > t0 && *t <= tb)
                .collect();
            if window.iter().any(|(_, z)| z[0] != 0.0 || z[1] != 0.0) {
                later += 1;
                continue;
            }
            assert!(window.len() >= 2, "{y:?}: {} samples", window.len());
            samples += window.len();
            for (t, z) in &window {
                let s = (t - t0) / (tb - t0);
                let line = ya[2] + s * (yb[2] - ya[2]);
                assert!(
                    (z[2] - line).abs() <= 4.0 * f64::EPSILON * line,
                    "{y:?}: y3 {} at {t}, on the line {line}",
                    z[2]
                );
            }
            // Run to an end time inside the sequence: sampled up to it, the last sample at
            // the end time itself, once, on the line.
            let te = t0 + 0.37 * (tb - t0);
            let mut cut = Recorder::default();
            let cut_end = Simulator::new(&m, o)
                .unwrap()
                .run(0.0, y, te, &mut cut)
                .unwrap()
                .y_end;
            let (last, rest) = cut.samples.split_last().unwrap();
            assert!(
                rest.iter().all(|(t, _)| *t < te),
                "{y:?}: more than one sample at or after {te}"
            );
            assert_eq!(last.0, te, "{y:?}");
            assert_eq!(last.1, cut_end, "{y:?}: the last sample is the end state");
            let slope = (yb[2] - ya[2]) / (tb - t0);
            assert!(
                slope > 0.0 && slope <= beta * q * (1.0 + 1e-9),
                "{y:?}: slope {slope}, β q {}",
                beta * q
            );
            checked += 1;
        }
    }
    assert!(
        checked >= 100 && samples >= 50 * checked,
        "checked {checked} ({samples} samples), later {later}, other {other}"
    );
    eprintln!("checked {checked} ({samples} samples), later {later}, other {other}");
}

/// For the sequence `sum` takes from `y`: whether it completed it, the impacts it solved one
/// by one, and the first of the states it passed through (`y`, then each post-impact state,
/// the first 1000) from which the cubic map alone sums the rest within the map's share of
/// `tol` (`sum` gives the map three quarters), if any.
fn takeover<M: ImpactingSystem<3>>(m: &M, y: [f64; 3], tol: f64) -> (bool, usize, Option<usize>) {
    let mut memory = SeriesMemory::default();
    let mut states = vec![y];
    let outcome = sum(m, 0.0, &y, tol, &mut memory, &mut |_, _, after| {
        if states.len() <= 1000 {
            states.push(*after)
        }
    });
    let (completed, solved) = match outcome {
        Outcome::Complete { .. } => (true, states.len() - 1),
        _ => (false, states.len() - 1),
    };
    let share = 0.75 * tol;
    let first = states.iter().position(|s| {
        matches!(cubic_sum(m, 0.0, s, share).0, Outcome::Complete { error, .. } if error <= share)
    });
    (completed, solved, first)
}

/// The series flights hand a sequence to the cubic map at most one flight after the first
/// state from which the map alone would sum it (its retries are predicted from scaling laws in
/// the speed, and may come a flight late, but must never put the map off), over a grid of
/// valves, seat forces and first speeds (345 sequences the map can take over), and under a
/// fading seat force (99).
/// On 2026-12-21 every one was handed over at the first such state.
#[test]
fn the_map_takes_over_within_a_flight_of_where_it_first_could() {
    // The lag of the hand-over, for the sequences the map could take over at some state.
    let check = |y: [f64; 3], t: (bool, usize, Option<usize>), what: &str| {
        let (completed, solved, first) = t;
        let first = first?;
        assert!(
            completed && first <= solved && solved - first <= 1,
            "{what} {y:?}: completed {completed}, {solved} flights solved, the map could sum \
             from flight {first}"
        );
        Some(solved - first)
    };
    let mut valve_lags = Vec::new();
    for q in [0.01, 0.03, 0.1, 0.3] {
        for delta in [5.0, 10.0, 20.0, 40.0] {
            let m = valve(q, delta);
            for y in states(delta, &[0.5, 0.43, 0.3, 0.1, 0.03, 0.01, 3e-3, 1e-3]) {
                valve_lags.extend(check(
                    y,
                    takeover(&m, y, 1e-11),
                    &format!("valve {q} {delta}"),
                ));
            }
        }
    }
    let mut fading_lags = Vec::new();
    for r in [0.8, 0.95] {
        let m = FadingGravity { r, series: true };
        for u in [0.3, 0.6, 0.9] {
            for k in 0..20 {
                let y = [0.0, 1e-4 * 300f64.powf(k as f64 / 19.0), u];
                fading_lags.extend(check(y, takeover(&m, y, 1e-10), &format!("fading r {r}")));
            }
        }
    }
    let count = |l: &[usize], n| l.iter().filter(|&&x| x == n).count();
    assert!(
        valve_lags.len() >= 300 && fading_lags.len() >= 90,
        "{} valve sequences (lags 0/1/2: {}/{}/{}), {} under fading gravity ({}/{}/{})",
        valve_lags.len(),
        count(&valve_lags, 0),
        count(&valve_lags, 1),
        count(&valve_lags, 2),
        fading_lags.len(),
        count(&fading_lags, 0),
        count(&fading_lags, 1),
        count(&fading_lags, 2)
    );
}
