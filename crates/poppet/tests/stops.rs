//! Stops beyond the seat, on two model families: a ball pushed up into a ceiling (closed-form
//! impacts and accumulation, and the mirror image of the bouncing ball) and the valve with an
//! upper lift stop (the pinned pressure and the release in closed form, identical events when
//! the stop is out of reach, chatter into the stop summed against resolved chatter).

mod common;

use poppet::ball::BouncingBall;
use poppet::equilibria::{pseudo_branch, pseudo_equilibrium};
use poppet::model::{AtStop, Bound, ImpactingSystem, Parameters, VectorField};
use poppet::orbits::{attracting_orbit, map, Section};
use poppet::sim::{ChatterMode, Event, Recorder, SimOptions, Simulator, Stop};
use poppet::sweep::WindowSettings;
use poppet::valve::{Valve, ValveParams};
use poppet::Error;

/// A ball between a floor (`x = 0`) and a ceiling (`x = h`), pushed up by a constant
/// acceleration `g`: it rises into the ceiling, bounces there with restitution `e` and comes
/// to rest against it (the mirror image of a ball dropped onto a floor).
#[derive(Debug, Clone, Copy)]
struct Ceiling {
    g: f64,
    e: f64,
    h: f64,
}

impl Parameters for Ceiling {
    fn param_names(&self) -> &'static [&'static str] {
        &["g", "e", "h"]
    }
    fn param(&self, name: &str) -> Result<f64, Error> {
        match name {
            "g" => Ok(self.g),
            "e" => Ok(self.e),
            "h" => Ok(self.h),
            _ => Err(Error::InvalidState(name.into())),
        }
    }
    fn with_param(&self, name: &str, _value: f64) -> Result<Self, Error> {
        Err(Error::InvalidState(name.into()))
    }
}

impl VectorField<2> for Ceiling {
    fn name(&self) -> &'static str {
        "ball-under-ceiling"
    }
    fn state_names(&self) -> [&'static str; 2] {
        ["x", "v"]
    }
    fn rhs(&self, y: &[f64; 2]) -> [f64; 2] {
        [y[1], self.g]
    }
    fn jacobian(&self, _y: &[f64; 2]) -> [[f64; 2]; 2] {
        [[0.0, 1.0], [0.0, 0.0]]
    }
}

impl ImpactingSystem<2> for Ceiling {
    const POS: usize = 0;
    const VEL: usize = 1;
    fn impact(&self, y: &[f64; 2]) -> [f64; 2] {
        [0.0, -self.e * y[1]]
    }
    fn impact_jacobian(&self, _y: &[f64; 2]) -> [[f64; 2]; 2] {
        [[1.0, 0.0], [0.0, -self.e]]
    }
    fn stuck_rhs(&self, _y: &[f64; 2]) -> [f64; 2] {
        [0.0, 0.0]
    }
    fn stops(&self) -> usize {
        2
    }
    fn stop_bound(&self, k: usize) -> Bound {
        if k == 1 {
            Bound::Upper(self.h)
        } else {
            Bound::Lower(0.0)
        }
    }
    fn stop_impact(&self, k: usize, y: &[f64; 2]) -> [f64; 2] {
        if k == 1 {
            [self.h, -self.e * y[1]]
        } else {
            self.impact(y)
        }
    }
    fn stop_impact_jacobian(&self, _k: usize, y: &[f64; 2]) -> [[f64; 2]; 2] {
        self.impact_jacobian(y)
    }
    fn stop_rhs(&self, _k: usize, _y: &[f64; 2]) -> [f64; 2] {
        [0.0, 0.0]
    }
    fn taylor<const K: usize>(&self, y: &[f64; 2], c: &mut [[f64; 2]; K]) -> bool {
        for (k, ck) in c.iter_mut().enumerate() {
            *ck = match k {
                0 => *y,
                1 => [y[1], self.g],
                2 => [0.5 * self.g, 0.0],
                _ => [0.0, 0.0],
            };
        }
        true
    }
}

fn record<M: ImpactingSystem<N>, const N: usize>(
    m: &M,
    opts: SimOptions,
    y0: [f64; N],
    t_end: f64,
) -> (Recorder<N>, poppet::sim::RunStats<N>) {
    let mut rec = Recorder::default();
    let stats = Simulator::new(m, opts)
        .unwrap()
        .run(0.0, y0, t_end, &mut rec)
        .unwrap();
    (rec, stats)
}

fn impacts<const N: usize>(rec: &Recorder<N>) -> Vec<(f64, [f64; N], [f64; N])> {
    rec.events
        .iter()
        .filter_map(|e| match e {
            Event::Impact { t, before, after } => Some((*t, *before, *after)),
            _ => None,
        })
        .collect()
}

fn first_stick<const N: usize>(rec: &Recorder<N>) -> Option<(f64, [f64; N], f64)> {
    rec.events.iter().find_map(|e| match e {
        Event::Stick { t, y, error } => Some((*t, *y, *error)),
        _ => None,
    })
}

#[test]
fn a_ball_pushed_into_a_ceiling_bounces_and_accumulates_at_the_closed_form() {
    // Released from rest at x0 below the ceiling: the mirror image of the bouncing ball
    // dropped from h - x0. Twenty cases over drop heights and restitutions.
    for drop in [0.05, 0.3, 1.0, 2.5, 7.0] {
        for e in [0.2, 0.5, 0.8, 0.9] {
            let ceiling = Ceiling {
                g: 9.81,
                e,
                h: 10.0,
            };
            let ball = BouncingBall::new(9.81, e).unwrap();
            let (rec, stats) = record(&ceiling, SimOptions::default(), [10.0 - drop, 0.0], 50.0);
            assert_eq!(stats.stop, Stop::Completed);
            let imp = impacts(&rec);
            assert!(
                !imp.is_empty(),
                "drop {drop}, e {e}: no impact at the ceiling"
            );
            for (k, (t, before, after)) in imp.iter().enumerate() {
                let exact = ball.impact_time(drop, k as u32);
                assert!(
                    (t - exact).abs() <= 1e-12 * (1.0 + exact),
                    "drop {drop}, e {e}: impact {k} at {t}, closed form {exact}"
                );
                assert_eq!(before[0], 10.0, "impacts are on the ceiling exactly");
                assert!(before[1] > 0.0, "moving into the ceiling");
                assert_eq!(after[1], -e * before[1], "the ceiling's law");
            }
            let (ts, ys, err) = first_stick(&rec).expect("comes to rest on the ceiling");
            let exact = ball.accumulation_time(drop);
            assert!(
                (ts - exact).abs() <= err + 1e-12 * (1.0 + exact),
                "drop {drop}, e {e}: rest at {ts}, closed form {exact} (estimate {err:e})"
            );
            assert_eq!(ys, [10.0, 0.0]);
            assert_eq!(stats.y_end, [10.0, 0.0], "held on the ceiling to the end");
            assert_eq!(stats.releases, 0);
            // The mirror image: the dropped ball's events, position reflected.
            let (mirror, _) = record(&ball, SimOptions::default(), [drop, 0.0], 50.0);
            let mi = impacts(&mirror);
            assert_eq!(mi.len(), imp.len(), "drop {drop}, e {e}: same impacts");
            for (a, b) in imp.iter().zip(&mi) {
                assert!((a.0 - b.0).abs() <= 1e-13 * (1.0 + a.0));
                assert!((a.1[1] + b.1[1]).abs() <= 1e-12 * (1.0 + b.1[1].abs()));
            }
        }
    }
}

#[test]
fn a_start_beyond_a_stop_is_refused() {
    let ceiling = Ceiling {
        g: 1.0,
        e: 0.5,
        h: 1.0,
    };
    let sim = Simulator::new(&ceiling, SimOptions::default()).unwrap();
    let err = sim
        .run(0.0, [1.5, 0.0], 1.0, &mut Recorder::default())
        .unwrap_err();
    assert!(err.to_string().contains("beyond stop 1"), "{err}");
}

fn valve(q: f64, delta: f64, lift_max: Option<f64>) -> Valve {
    Valve::new(ValveParams {
        q,
        delta,
        lift_max,
        ..ValveParams::default()
    })
    .unwrap()
}

/// Time for the pressure held against the stop to go from `a` to `b` under
/// `y3' = β (q − m √y3)`: with `u = √y3`, `t = (2/β) [−u/m − (q/m²) ln|q − m u|]` from `√a`
/// to `√b`.
fn held_time(beta: f64, q: f64, m: f64, a: f64, b: f64) -> f64 {
    let prim = |u: f64| -u / m - q / (m * m) * (q - m * u).abs().ln();
    2.0 / beta * (prim(b.sqrt()) - prim(a.sqrt()))
}

#[test]
fn pinned_against_the_stop_the_pressure_is_q_over_lift_squared_or_the_valve_leaves_at_lift_plus_delta(
) {
    // Both sides of the border (q / y_max)² = y_max + δ, 72 cases.
    let beta = ValveParams::default().beta;
    for top in [0.5, 1.0, 2.0, 4.0] {
        for delta in [5.0, 10.0, 20.0] {
            let border = top + delta;
            for factor in [0.5f64, 0.9, 0.99, 1.01, 1.1, 2.0] {
                let q = top * (factor * border).sqrt();
                let pinned = (q / top) * (q / top);
                let v = valve(q, delta, Some(top));
                let y0 = [top, 0.0, 1.05 * border];
                if factor > 1.0 {
                    // The pressure settles on (q / y_max)², with the rate β y_max / (2 √p).
                    let rate = beta * top / (2.0 * pinned.sqrt());
                    let (rec, stats) = record(&v, SimOptions::default(), y0, 40.0 / rate);
                    assert_eq!(stats.releases, 0, "top {top}, δ {delta}, ×{factor}");
                    assert_eq!(stats.y_end[0], top);
                    assert_eq!(stats.y_end[1], 0.0);
                    assert!(
                        (stats.y_end[2] - pinned).abs() <= 1e-9 * pinned,
                        "top {top}, δ {delta}, ×{factor}: {} vs {pinned}",
                        stats.y_end[2]
                    );
                    assert!(matches!(rec.events[0], Event::Stick { .. }));
                } else {
                    let (rec, _) = record(&v, SimOptions::default(), y0, 40.0);
                    let (t, y) = rec
                        .events
                        .iter()
                        .find_map(|e| match e {
                            Event::Release { t, y } => Some((*t, *y)),
                            _ => None,
                        })
                        .expect("the valve leaves the stop");
                    assert!(
                        (y[2] - border).abs() <= 1e-12 * border,
                        "top {top}, δ {delta}, ×{factor}: leaves at {} not {border}",
                        y[2]
                    );
                    let exact = held_time(beta, q, top, y0[2], border);
                    assert!(
                        (t - exact).abs() <= 1e-9 * (1.0 + exact),
                        "top {top}, δ {delta}, ×{factor}: leaves at t = {t}, closed form {exact}"
                    );
                    assert_eq!(y[0], top);
                    // And it moves away from the stop: the next event is not at the stop.
                    let after = rec
                        .events
                        .iter()
                        .skip_while(|e| !matches!(e, Event::Release { .. }))
                        .nth(1);
                    if let Some(Event::Impact { before, .. }) = after {
                        assert!(before[0] != top || before[1] > 1e-6);
                    }
                }
            }
        }
    }
}

#[test]
fn a_stop_out_of_reach_changes_no_event() {
    // Over a grid of (q, δ): a stop far away, and one just above the largest lift the run
    // reaches without it; events and end states identical bit for bit.
    for q in [0.1, 0.5, 1.0, 2.0, 4.0, 7.0] {
        for delta in [3.0, 10.0, 25.0] {
            let free = valve(q, delta, None);
            let y0 = free.default_start();
            let (rec, _) = record(&free, SimOptions::default(), y0, 150.0);
            let peak = rec
                .events
                .iter()
                .filter_map(|e| match e {
                    Event::Maximum { y, .. } => Some(y[0]),
                    _ => None,
                })
                .fold(y0[0], f64::max);
            let opts = SimOptions {
                maxima: true,
                ..SimOptions::default()
            };
            let (rec, stats) = record(&free, opts, y0, 150.0);
            let peak = rec
                .events
                .iter()
                .filter_map(|e| match e {
                    Event::Maximum { y, .. } => Some(y[0]),
                    _ => None,
                })
                .fold(peak, f64::max);
            for top in [1e3, 1.001 * peak] {
                let stopped = valve(q, delta, Some(top));
                let (r2, s2) = record(&stopped, opts, y0, 150.0);
                assert_eq!(r2.events, rec.events, "q {q}, δ {delta}, top {top}");
                assert_eq!(s2.y_end, stats.y_end);
                assert_eq!(s2.impacts, stats.impacts);
            }
        }
    }
}

fn resolved(rtol: f64) -> SimOptions {
    let mut o = SimOptions::at_tolerance(rtol);
    o.chatter = ChatterMode::Resolve;
    o.velocity_floor = 1e-13;
    o
}

fn summed(rtol: f64, tol: f64) -> SimOptions {
    let mut o = SimOptions::at_tolerance(rtol);
    o.chatter = ChatterMode::Sum { tol };
    o
}

#[test]
fn chatter_into_the_upper_stop_summed_agrees_with_resolved_chatter() {
    // Thrown up into the stop with the pressure pushing into it: impacts accumulate there.
    // The resolved reference runs on the model seen from the stop (`AtStop`, the stop as its
    // seat): there the gap near the stop keeps its relative precision, where the lift near
    // y_max resolves flights only down to heights of an ulp of y_max (speeds near 1e-8).
    for (q, delta, top, y0) in [
        (20.0, 10.0, 1.0, [0.5, 1.0, 16.0]),
        (8.0, 5.0, 0.5, [0.2, 0.5, 7.0]),
        (30.0, 20.0, 2.0, [1.0, 2.0, 26.0]),
    ] {
        let v = valve(q, delta, Some(top));
        let view = AtStop::new(&v, 1);
        let z0 = view.frame().to(&y0, 0, 1);
        let reference = |o: SimOptions| {
            let (rec, _) = record(&view, o, z0, 5.0);
            let (t, z, e) = first_stick(&rec).expect("chatter ends in sticking");
            assert_eq!(z[0], 0.0);
            (t, e, impacts(&rec).len())
        };
        let (t_ref, e_ref, n_ref) = reference(resolved(1e-14));
        let (t_13, _, _) = reference(resolved(1e-13));
        let integration = (t_ref - t_13).abs();
        assert!(
            integration < 1e-10,
            "reference not converged: {integration:e}"
        );
        assert!(
            n_ref > 100,
            "resolved chatter has {n_ref} impacts at the stop"
        );
        for tol in [1e-7, 1e-9, 1e-11] {
            let (rec, _) = record(&v, summed(1e-14, tol), y0, 5.0);
            let (t, y, e) = first_stick(&rec).expect("chatter into the stop ends in sticking");
            assert_eq!(y[0], top);
            assert_eq!(y[1], 0.0);
            let n = impacts(&rec).iter().filter(|i| i.1[0] == top).count();
            let bound = e + e_ref + integration;
            assert!(
                (t - t_ref).abs() <= bound,
                "q {q}, tol {tol:e}: {t} vs {t_ref}: {:e} > {bound:e}",
                (t - t_ref).abs()
            );
            assert!(e <= tol, "estimate {e:e} above {tol:e}");
            assert!(n < n_ref, "the map summed some impacts ({n} of {n_ref})");
        }
    }
}

#[test]
fn the_impact_map_through_the_ceiling_has_the_closed_form_value_and_jacobian() {
    // Floor to floor with a ceiling bounce between: leaving the floor at r w, the ball meets
    // the ceiling at u = √(r²w² − 2gh), leaves it at −e u and lands at w' = √(e²u² + 2gh);
    // dw'/dw = e² r² w / w' and the time is (r w − u)/g + (w' − e u)/g.
    let g = 9.81;
    for h in [0.5, 2.0, 5.0] {
        for (r, e) in [(0.9, 0.5), (0.8, 0.8), (0.95, 0.3)] {
            let model = Ceiling { g, e, h };
            let floor_r = FloorAndCeiling { inner: model, r };
            for wf in [1.05, 1.3, 2.0, 4.0] {
                let w = wf * (2.0 * g * h).sqrt() / r;
                let s = map(
                    &floor_r,
                    Section::Impact,
                    &[0.0, -w],
                    &SimOptions::at_tolerance(1e-12),
                )
                .unwrap();
                let u = (r * r * w * w - 2.0 * g * h).sqrt();
                let w1 = (e * e * u * u + 2.0 * g * h).sqrt();
                let time = (r * w - u) / g + (w1 - e * u) / g;
                let slope = e * e * r * r * w / w1;
                assert!(
                    (s.next[1] + w1).abs() <= 1e-10 * w1,
                    "h {h} r {r} e {e} w {w}"
                );
                assert!(
                    (s.time - time).abs() <= 1e-10 * time,
                    "time {} vs {time}",
                    s.time
                );
                assert!(
                    (s.jacobian[(1, 1)] - slope).abs() <= 1e-8 * slope,
                    "h {h} r {r} e {e} w {w}: slope {} vs {slope}",
                    s.jacobian[(1, 1)]
                );
            }
        }
    }
}

/// The ball of [`Ceiling`] falling onto a floor (restitution `r`) instead of being pushed up.
#[derive(Debug, Clone, Copy)]
struct FloorAndCeiling {
    inner: Ceiling,
    r: f64,
}

impl Parameters for FloorAndCeiling {
    fn param_names(&self) -> &'static [&'static str] {
        &["g", "e", "h"]
    }
    fn param(&self, name: &str) -> Result<f64, Error> {
        self.inner.param(name)
    }
    fn with_param(&self, name: &str, _value: f64) -> Result<Self, Error> {
        Err(Error::InvalidState(name.into()))
    }
}

impl VectorField<2> for FloorAndCeiling {
    fn name(&self) -> &'static str {
        "ball-between-floor-and-ceiling"
    }
    fn state_names(&self) -> [&'static str; 2] {
        ["x", "v"]
    }
    fn rhs(&self, y: &[f64; 2]) -> [f64; 2] {
        [y[1], -self.inner.g]
    }
    fn jacobian(&self, _y: &[f64; 2]) -> [[f64; 2]; 2] {
        [[0.0, 1.0], [0.0, 0.0]]
    }
}

impl ImpactingSystem<2> for FloorAndCeiling {
    const POS: usize = 0;
    const VEL: usize = 1;
    fn impact(&self, y: &[f64; 2]) -> [f64; 2] {
        [0.0, -self.r * y[1]]
    }
    fn impact_jacobian(&self, _y: &[f64; 2]) -> [[f64; 2]; 2] {
        [[1.0, 0.0], [0.0, -self.r]]
    }
    fn stuck_rhs(&self, _y: &[f64; 2]) -> [f64; 2] {
        [0.0, 0.0]
    }
    fn stops(&self) -> usize {
        2
    }
    fn stop_bound(&self, k: usize) -> Bound {
        self.inner.stop_bound(k)
    }
    fn stop_impact(&self, k: usize, y: &[f64; 2]) -> [f64; 2] {
        if k == 1 {
            self.inner.stop_impact(1, y)
        } else {
            self.impact(y)
        }
    }
    fn stop_impact_jacobian(&self, k: usize, y: &[f64; 2]) -> [[f64; 2]; 2] {
        if k == 1 {
            self.inner.stop_impact_jacobian(1, y)
        } else {
            self.impact_jacobian(y)
        }
    }
    fn stop_rhs(&self, _k: usize, _y: &[f64; 2]) -> [f64; 2] {
        [0.0, 0.0]
    }
}

#[test]
fn valve_orbits_through_both_stops_have_the_jacobian_of_their_map() {
    // The period-1 orbit at q = 2, δ = 10 with its lift cut by an upper stop: over a grid of
    // stops, each orbit found impacts both stops (checked by simulation), and its map's
    // analytic Jacobian agrees with central differences of the map.
    let opts = SimOptions::at_tolerance(1e-12);
    let mut found = 0;
    for i in 0..24 {
        let top = 1.28 + 0.0075 * i as f64;
        let v = valve(2.0, 10.0, Some(top));
        let Ok(orbit) = attracting_orbit(&v, v.default_start(), &opts, &WindowSettings::default())
        else {
            continue;
        };
        if orbit.sticks || orbit.section != Section::Impact {
            continue;
        }
        let y: [f64; 3] = orbit.point.clone().try_into().unwrap();
        let (rec, _) = record(&v, opts, v.impact(&y), orbit.period * 0.999);
        let at_top = impacts(&rec).iter().filter(|i| i.1[0] == top).count();
        if at_top == 0 {
            continue;
        }
        found += 1;
        let s = map(&v, Section::Impact, &y, &opts).unwrap();
        for j in [1, 2] {
            let h = 1e-6 * (1.0 + y[j].abs());
            let (mut yp, mut ym) = (y, y);
            yp[j] += h;
            ym[j] -= h;
            let (sp, sm) = (
                map(&v, Section::Impact, &yp, &opts).unwrap(),
                map(&v, Section::Impact, &ym, &opts).unwrap(),
            );
            for r in [1, 2] {
                let fd = (sp.next[r] - sm.next[r]) / (2.0 * h);
                let an = s.jacobian[(r, j)];
                assert!(
                    (fd - an).abs() <= 1e-5 * (1.0 + an.abs()),
                    "top {top}: d{r}/d{j} analytic {an} vs differences {fd}"
                );
            }
        }
    }
    assert!(
        found >= 8,
        "only {found} orbits through both stops in the grid"
    );
}

#[test]
fn valve_pseudo_equilibria_are_the_closed_form_on_both_sides_of_their_border() {
    // On the upper stop: y3 = (q / y_max)², eigenvalue −β y_max / (2 √y3) = −β y_max² / (2q),
    // held while y3 > y_max + δ. 3 × 3 × 100 values of q spanning the border, and the border
    // located by the branch at q = y_max √(y_max + δ).
    let beta = ValveParams::default().beta;
    for top in [0.5f64, 1.0, 2.0] {
        for delta in [5.0, 10.0, 20.0] {
            let qb = top * (top + delta).sqrt();
            let values: Vec<f64> = (0..100).map(|i| qb * (0.5005 + 0.01 * i as f64)).collect();
            let v = valve(qb, delta, Some(top));
            let guess = [top, 0.0, top + delta];
            for &q in &values {
                let m = valve(q, delta, Some(top));
                let p = pseudo_equilibrium(&m, 1, &guess).unwrap();
                let y3 = (q / top) * (q / top);
                assert!(
                    (p.y[2] - y3).abs() <= 1e-12 * y3,
                    "q {q}: {} vs {y3}",
                    p.y[2]
                );
                assert_eq!((p.y[0], p.y[1]), (top, 0.0));
                let lambda = -beta * top * top / (2.0 * q);
                assert!(
                    (p.eigenvalues[0][0] - lambda).abs() <= 1e-6 * lambda.abs(),
                    "q {q}: eigenvalue {:?} vs {lambda}",
                    p.eigenvalues[0]
                );
                assert_eq!(p.admissible, y3 > top + delta, "q {q}, border {qb}");
                assert_eq!(p.stable, p.admissible);
            }
            let b = pseudo_branch(&v, 1, "q", &values, &guess).unwrap();
            assert_eq!(b.points.len(), values.len());
            assert_eq!(b.borders.len(), 1, "top {top}, δ {delta}");
            assert!(
                (b.borders[0] - qb).abs() <= 1e-12 * qb,
                "border {} vs {qb}",
                b.borders[0]
            );
        }
    }
}

/// A second family for the pseudo-equilibria: a piston with a gas spring of pressure `p`
/// (`x'' = −x + p − c`), its gas refilled at rate `a` and leaking as `b p²`; held against an
/// upper stop at `h` while `p > h + c`, where `p' = a − b p² − s p` (`s` the stop's bleed).
/// Closed form on the stop: `p = (−s + √(s² + 4ab)) / 2b`, eigenvalue `−√(s² + 4ab)`.
#[derive(Debug, Clone, Copy)]
struct Piston {
    a: f64,
    b: f64,
    c: f64,
    s: f64,
    h: f64,
}

impl Parameters for Piston {
    fn param_names(&self) -> &'static [&'static str] {
        &["a"]
    }
    fn param(&self, name: &str) -> Result<f64, Error> {
        match name {
            "a" => Ok(self.a),
            _ => Err(Error::InvalidState(name.into())),
        }
    }
    fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
        match name {
            "a" => Ok(Piston { a: value, ..*self }),
            _ => Err(Error::InvalidState(name.into())),
        }
    }
}

impl VectorField<3> for Piston {
    fn name(&self) -> &'static str {
        "piston"
    }
    fn state_names(&self) -> [&'static str; 3] {
        ["x", "v", "p"]
    }
    fn rhs(&self, y: &[f64; 3]) -> [f64; 3] {
        [y[1], -y[0] + y[2] - self.c, self.a - self.b * y[2] * y[2]]
    }
    fn jacobian(&self, y: &[f64; 3]) -> [[f64; 3]; 3] {
        [
            [0.0, 1.0, 0.0],
            [-1.0, 0.0, 1.0],
            [0.0, 0.0, -2.0 * self.b * y[2]],
        ]
    }
}

impl ImpactingSystem<3> for Piston {
    const POS: usize = 0;
    const VEL: usize = 1;
    fn impact(&self, y: &[f64; 3]) -> [f64; 3] {
        common::seat_impact(0.5, y)
    }
    fn impact_jacobian(&self, _y: &[f64; 3]) -> [[f64; 3]; 3] {
        common::seat_impact_jacobian(0.5)
    }
    fn stuck_rhs(&self, y: &[f64; 3]) -> [f64; 3] {
        [0.0, 0.0, self.a - self.b * y[2] * y[2]]
    }
    fn stops(&self) -> usize {
        2
    }
    fn stop_bound(&self, k: usize) -> Bound {
        if k == 1 {
            Bound::Upper(self.h)
        } else {
            Bound::Lower(0.0)
        }
    }
    fn stop_impact(&self, k: usize, y: &[f64; 3]) -> [f64; 3] {
        if k == 1 {
            [self.h, -0.5 * y[1], y[2]]
        } else {
            self.impact(y)
        }
    }
    fn stop_rhs(&self, k: usize, y: &[f64; 3]) -> [f64; 3] {
        if k == 1 {
            [0.0, 0.0, self.a - self.b * y[2] * y[2] - self.s * y[2]]
        } else {
            self.stuck_rhs(y)
        }
    }
}

#[test]
fn piston_pseudo_equilibria_match_their_closed_form_and_border() {
    let (b, c, s, h) = (0.5, 1.0, 0.3, 2.0);
    // Held while p > h + c = 3: a_border = b 9 + s 3.
    let a_border = b * 9.0 + s * 3.0;
    let values: Vec<f64> = (0..200)
        .map(|i| a_border * (0.3005 + 0.007 * i as f64))
        .collect();
    let model = Piston {
        a: values[0],
        b,
        c,
        s,
        h,
    };
    for &a in &values {
        let m = Piston { a, ..model };
        let p = pseudo_equilibrium(&m, 1, &[h, 0.0, 1.0]).unwrap();
        let root = (s * s + 4.0 * a * b).sqrt();
        let exact = (-s + root) / (2.0 * b);
        assert!((p.y[2] - exact).abs() <= 1e-12 * exact, "a {a}");
        assert!((p.eigenvalues[0][0] + root).abs() <= 1e-6 * root, "a {a}");
        assert_eq!(p.admissible, exact > h + c, "a {a}");
        assert!((p.force - (h + c - exact)).abs() <= 1e-12 * exact);
    }
    let br = pseudo_branch(&model, 1, "a", &values, &[h, 0.0, 1.0]).unwrap();
    assert_eq!(br.borders.len(), 1);
    assert!((br.borders[0] - a_border).abs() <= 1e-12 * a_border);
    // The seat (stop 0) has the same held field without the bleed; stop 2 does not exist.
    assert!(pseudo_equilibrium(&model, 2, &[0.0, 0.0, 1.0]).is_err());
}

#[test]
fn the_classification_tells_pinned_and_bouncing_on_the_stop_from_seat_motions() {
    use poppet::sweep::{attractor, Class};
    let w = WindowSettings::default();
    let opts = SimOptions::default();
    // Pinned: started on the stop above the border, 30 flows.
    for i in 0..30 {
        let (top, delta) = (1.0f64, 10.0);
        let q = top * (top + delta).sqrt() * (1.02 + 0.05 * i as f64);
        let v = valve(q, delta, Some(top));
        let pinned = (q / top) * (q / top);
        let a = attractor(&v, [top, 0.0, 1.01 * pinned], &opts, &w).unwrap();
        assert_eq!(a.class, Class::Pinned, "q {q}");
        assert!((a.y_end[2] - pinned).abs() <= 1e-9 * pinned);
    }
    // At q = 2, δ = 10 the free valve's period-1 orbit lifts to about 1.45: a stop at 1.1 turns
    // it into a motion that bounces on the stop without reaching the seat.
    let v = valve(2.0, 10.0, Some(1.1));
    let a = attractor(&v, v.default_start(), &opts, &w).unwrap();
    assert!(matches!(a.class, Class::ImpactingStop(_)), "{:?}", a.class);
    assert!(a
        .samples
        .iter()
        .all(|s| s.kind != poppet::sweep::SampleKind::Impact));
    assert_eq!(Class::parse(&a.class.name()), Some(a.class));
    assert_eq!(Class::parse("pinned"), Some(Class::Pinned));
}

#[test]
fn a_branch_of_orbits_through_both_stops_is_continued_in_the_stops_height() {
    use poppet::cont::Settings;
    use poppet::orbits::branch::continue_orbit;
    use poppet::orbits::OrbitKind;
    // The period-1 orbit at q = 2, δ = 10 cut by a stop at 1.32, followed in the stop's
    // height: every point is a fixed point of the map (applied afresh), and the stop is hit
    // once per period all along.
    let opts = SimOptions::at_tolerance(1e-11);
    let v = valve(2.0, 10.0, Some(1.32));
    let orbit = attracting_orbit(&v, v.default_start(), &opts, &WindowSettings::default()).unwrap();
    let y0: [f64; 3] = orbit.point.clone().try_into().unwrap();
    let settings = Settings {
        step: 0.005,
        max_step: 0.01,
        max_points: 40,
        ..Settings::default()
    };
    let branch = continue_orbit(
        &v,
        OrbitKind::Impacting(1),
        &y0,
        "lift_max",
        1.4,
        &opts,
        &settings,
    )
    .unwrap();
    assert!(branch.len() >= 5, "{} points", branch.len());
    for p in &branch {
        let m = v.with_param("lift_max", p.param).unwrap();
        let y: [f64; 3] = p.state.clone().try_into().unwrap();
        let s = map(&m, Section::Impact, &y, &opts).unwrap();
        for i in [1, 2] {
            assert!(
                (s.next[i] - y[i]).abs() <= 1e-8 * (1.0 + y[i].abs()),
                "top {}: component {i} maps to {} from {}",
                p.param,
                s.next[i],
                y[i]
            );
        }
        let (rec, _) = record(&m, opts, m.impact(&y), 0.999 * p.period);
        let at_top = impacts(&rec).iter().filter(|i| i.1[0] == p.param).count();
        assert_eq!(at_top, 1, "top {}: {at_top} impacts at the stop", p.param);
    }
}

#[test]
fn bounces_between_floor_and_ceiling_are_not_summed_as_chatter_on_the_floor() {
    // Thrown up from 0.1 h under gravity, the ball bounces between ceiling and floor. The
    // seat holds it (gravity points into the floor), so after each floor impact the chatter
    // map is a candidate, but it sees the floor alone: it must not sum bounces that reach
    // the ceiling. Each impact is compared with the closed form, stop by stop, while the ball
    // still reaches the ceiling, over gaps from 1e-3 to 2.
    let g = 9.81;
    let mut checked = 0;
    for h in [1e-3, 0.02, 0.5, 2.0] {
        for (r, e) in [(0.95, 0.9), (0.9, 0.8)] {
            for k in [3.0, 6.0, 10.0] {
                let model = FloorAndCeiling {
                    inner: Ceiling { g, e, h },
                    r,
                };
                let reach = (2.0 * g * h).sqrt();
                // The closed-form sequence: (time, at the ceiling).
                let mut want = Vec::new();
                let v0 = k * reach;
                let u = (v0 * v0 - 2.0 * g * 0.9 * h).sqrt();
                let mut t = (v0 - u) / g;
                let mut up = u;
                loop {
                    want.push((t, true));
                    let w = (e * e * up * up + 2.0 * g * h).sqrt();
                    t += (w - e * up) / g;
                    want.push((t, false));
                    let s = r * w;
                    if s * s < 2.0 * g * h * 1.01 {
                        break;
                    }
                    let u = (s * s - 2.0 * g * h).sqrt();
                    t += (s - u) / g;
                    up = u;
                }
                let t_end = want.last().unwrap().0 * (1.0 + 1e-9);
                let (rec, _) = record(
                    &model,
                    SimOptions::at_tolerance(1e-12),
                    [0.1 * h, v0],
                    t_end,
                );
                let got = impacts(&rec);
                assert_eq!(got.len(), want.len(), "h {h} r {r} e {e} k {k}");
                for ((tg, before, _), (tw, ceiling)) in got.iter().zip(&want) {
                    assert_eq!(before[0] == h, *ceiling, "h {h} r {r} e {e} k {k}: at {tw}");
                    assert!(
                        (tg - tw).abs() <= 1e-10 * tw,
                        "h {h} r {r} e {e} k {k}: {tg} vs {tw}"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 100, "{checked}");
}

#[test]
fn a_valve_held_on_its_lift_stop_settles_on_the_pseudo_equilibrium() {
    // Above the border q = y_max √(y_max + δ) the valve comes to rest on its upper stop with
    // y3 = (q / y_max)²: with settle_tol the run stops there (Settled) once the held flow is
    // below the tolerance, and without it goes on to the end, still on the stop.
    for top in [0.5f64, 1.0] {
        for delta in [5.0, 10.0] {
            let qb = top * (top + delta).sqrt();
            for q in [1.2 * qb, 2.0 * qb] {
                let v = valve(q, delta, Some(top));
                let mut o = SimOptions::at_tolerance(1e-10);
                o.settle_tol = Some(1e-9);
                o.sampling = poppet::sim::Sampling::Steps;
                let (rec, stats) = record(&v, o, [0.5 * top, 0.0, delta], 1e4);
                assert_eq!(stats.stop, Stop::Settled, "top {top}, δ {delta}, q {q}");
                let y = stats.y_end;
                let p = (q / top).powi(2);
                assert_eq!([y[0], y[1]], [top, 0.0]);
                // Held, y3' = β (q − y_max √y3): settled within the tolerance's share of it,
                // at the first step end held where it is (the one before is not).
                let beta = ValveParams::default().beta;
                let rate = |y: &[f64; 3]| (beta * (q - top * y[2].sqrt())).abs();
                assert!(rate(&y) <= 1e-9 * (1.0 + y[2]), "{:e}", rate(&y));
                let (_, before) = rec
                    .samples
                    .iter()
                    .rev()
                    .find(|(t, _)| *t < stats.t_end)
                    .unwrap();
                assert_eq!([before[0], before[1]], [top, 0.0]);
                assert!(
                    rate(before) > 1e-9 * (1.0 + before[2]),
                    "{:e}",
                    rate(before)
                );
                let rate = rate(&y);
                // and y3 - p = (√y3 − √p)(√y3 + √p) with |√y3 − √p| = rate / (β y_max).
                let gap = rate / (beta * top) * (y[2].sqrt() + p.sqrt());
                assert!((y[2] - p).abs() <= gap * (1.0 + 1e-6) + 1e-13 * p);
                o.settle_tol = None;
                o.sampling = poppet::sim::Sampling::None;
                let (_, stats) = record(&v, o, [0.5 * top, 0.0, delta], 200.0);
                assert_eq!((stats.stop, stats.t_end), (Stop::Completed, 200.0));
                assert_eq!([stats.y_end[0], stats.y_end[1]], [top, 0.0]);
            }
        }
    }
}

/// With a second stop in reach of the flights, each step is scanned for both stops, and the
/// maxima found before the first contact are kept. A ball bounced up towards a ceiling it
/// does not quite reach, from 0.5 h to 0.999 h: every apex is reported, at the closed-form
/// time and height, and no contact with the ceiling.
#[test]
fn the_apexes_below_a_ceiling_in_reach_are_all_reported() {
    let g = 9.81;
    let h = 1.0;
    let mut near = 0;
    for r in [0.5, 0.8] {
        for k in 0..100 {
            let top = 0.5 + 0.499 * k as f64 / 99.0;
            let model = FloorAndCeiling {
                inner: Ceiling { g, e: 0.9, h },
                r,
            };
            // Closed form: flight n leaves the floor at speed rⁿ v0 and peaks halfway.
            let v0 = (2.0 * g * top * h).sqrt();
            let mut want = Vec::new();
            let (mut t, mut v) = (0.0, v0);
            for _ in 0..4 {
                want.push((t + v / g, v * v / (2.0 * g)));
                t += 2.0 * v / g;
                v *= r;
            }
            let mut o = SimOptions::at_tolerance(1e-12);
            o.chatter = ChatterMode::Resolve;
            let (rec, _) = record(&model, o, [0.0, v0], t - 0.5 * v / r / g);
            let maxima: Vec<(f64, f64)> = rec
                .events
                .iter()
                .filter_map(|e| match e {
                    Event::Maximum { t, y } => Some((*t, y[0])),
                    _ => None,
                })
                .collect();
            assert_eq!(maxima.len(), want.len(), "r {r}, top {top}: {maxima:?}");
            for ((t, x), (tw, xw)) in maxima.iter().zip(&want) {
                assert!(
                    (t - tw).abs() <= 1e-9 && (x - xw).abs() <= 1e-12,
                    "r {r}, top {top}: ({t}, {x}) vs ({tw}, {xw})"
                );
            }
            assert!(
                impacts(&rec).iter().all(|i| i.1[0] < 0.5 * h),
                "r {r}, top {top}: the ceiling is not reached"
            );
            near += usize::from(top > 0.9);
        }
    }
    assert!(near > 20);
}

/// A ball thrown up to just above or just below a ceiling, with flights long enough for the
/// steps near the apex to span several time units (the field is exactly parabolic, so the
/// stepper's steps grow to their cap): the ceiling is hit exactly when the apex lies above
/// it, at the closed-form time, however short the stretch above it is.
#[test]
fn a_ceiling_grazed_by_a_long_flight_is_hit_exactly_when_the_apex_passes_it() {
    let g = 1.0;
    let mut hits = 0;
    for top in [20.0, 50.0, 200.0] {
        for k in -30i32..=30 {
            if k == 0 {
                continue;
            }
            // Apex at top + ε, ε from ±1e-8 to ±1e-1 of the height.
            let eps =
                (k as f64).signum() * top * 10f64.powf(-8.0 + 7.0 * (k.abs() - 1) as f64 / 29.0);
            let model = FloorAndCeiling {
                inner: Ceiling { g, e: 0.5, h: top },
                r: 0.5,
            };
            let v0 = (2.0 * g * (top + eps)).sqrt();
            let mut o = SimOptions::at_tolerance(1e-12);
            o.chatter = ChatterMode::Resolve;
            o.maxima = false;
            let (rec, _) = record(&model, o, [0.0, v0], 1.5 * v0 / g);
            let first = impacts(&rec).first().copied();
            if eps > 0.0 {
                let (t, before, _) =
                    first.unwrap_or_else(|| panic!("top {top}, ε {eps:e}: missed"));
                let want = (v0 - (v0 * v0 - 2.0 * g * top).sqrt()) / g;
                assert_eq!(before[0], top, "top {top}, ε {eps:e}: at the ceiling");
                assert!(
                    (t - want).abs() <= 1e-6 * want,
                    "top {top}, ε {eps:e}: hit at {t}, closed form {want}"
                );
                hits += 1;
            } else {
                assert!(
                    first.is_none_or(|i| i.1[0] == 0.0),
                    "top {top}, ε {eps:e}: a ceiling below the apex was hit"
                );
            }
        }
    }
    assert_eq!(hits, 90);
}

/// Uniform samples while the valve is held against its lift stop lie on the stop, at rest,
/// with the pressure of the closed-form held phase (the phase is integrated in the stop's
/// frame; the samples are in the model's coordinates). Both sides of the border, where the
/// valve stays pinned and where it leaves.
#[test]
fn samples_held_on_the_lift_stop_lie_on_it_with_the_closed_form_pressure() {
    let beta = ValveParams::default().beta;
    let mut checked = 0;
    for top in [0.5, 1.0, 2.0, 4.0] {
        for delta in [5.0, 10.0, 20.0] {
            let border = top + delta;
            for factor in [0.5f64, 0.9, 0.99, 1.01, 1.1, 2.0] {
                let q = top * (factor * border).sqrt();
                let v = valve(q, delta, Some(top));
                let y0 = [top, 0.0, 1.05 * border];
                // Held until the release, or if pinned, until the pressure is halfway to
                // (q / y_max)².
                let pinned = (q / top) * (q / top);
                let held = if factor < 1.0 {
                    held_time(beta, q, top, y0[2], border)
                } else {
                    held_time(beta, q, top, y0[2], 0.5 * (y0[2] + pinned))
                };
                assert!(held.is_finite() && held > 0.0, "{held}");
                let o = SimOptions {
                    sampling: poppet::sim::Sampling::Every(held / 16.0),
                    ..SimOptions::default()
                };
                let (rec, _) = record(&v, o, y0, held);
                for (t, y) in rec.samples.iter().filter(|(t, _)| *t < held * (1.0 - 1e-9)) {
                    assert_eq!([y[0], y[1]], [top, 0.0], "top {top}, δ {delta}: at {t}");
                    let exact = held_time(beta, q, top, y0[2], y[2]);
                    assert!(
                        (exact - t).abs() <= 1e-9 * (1.0 + t),
                        "top {top}, δ {delta}, ×{factor}: p = {} at {t}, closed form at {exact}",
                        y[2]
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked >= 72 * 15, "{checked}");
}

/// A run of a fixed model from a fixed start, to an end time with an event budget.
type RunTo = Box<dyn Fn(f64, u64) -> (Recorder<3>, poppet::sim::RunStats<3>)>;

/// Released from a stop away from the origin (a lift stop at x = h), the system opens a gap
/// that stays below the resolution of the position there (an ulp of h) for a while. Runs that
/// end from 1e-12 to 1e-3 (relative) after the release must reach their end time with one
/// release and no contact after it (until 2026-12-17 the departure read the unresolved gap as
/// a contact and grazed the stop again and again at the release time, until the event
/// budget ran out). On the valve (lifts 0.5 to 4) and on the piston (stops at 0.5 to 1000,
/// so that the resolution must scale with the stop: one fixed in absolute terms fails there),
/// at two tolerances.
#[test]
fn a_release_from_an_upper_stop_just_before_the_end_leaves_it_once() {
    let mut models: Vec<(String, RunTo)> = Vec::new();
    for top in [0.5f64, 1.0, 2.0, 4.0] {
        for delta in [5.0, 10.0] {
            let border = top + delta;
            let q = top * (0.5 * border).sqrt();
            let v = valve(q, delta, Some(top));
            for rtol in [1e-10, 1e-12] {
                models.push((
                    format!("valve, lift {top}, δ {delta}, rtol {rtol:e}"),
                    Box::new(move |t_end, budget| {
                        let mut o = SimOptions::at_tolerance(rtol);
                        o.max_events = budget;
                        record(&v, o, [top, 0.0, 1.05 * border], t_end)
                    }),
                ));
            }
        }
    }
    for h in [0.5, 2.0, 100.0, 1000.0] {
        let (b, c, s) = (0.5, 1.0, 0.3);
        // Below the border a = b (h + c)² + s (h + c) the held pressure falls to h + c.
        let a = 0.5 * (b * (h + c) * (h + c) + s * (h + c));
        let m = Piston { a, b, c, s, h };
        for rtol in [1e-10, 1e-12] {
            models.push((
                format!("piston, stop {h}, rtol {rtol:e}"),
                Box::new(move |t_end, budget| {
                    let mut o = SimOptions::at_tolerance(rtol);
                    o.max_events = budget;
                    record(&m, o, [h, 0.0, 2.0 * (h + c)], t_end)
                }),
            ));
        }
    }
    let mut checked = 0;
    for (name, run) in &models {
        let (rec, _) = run(50.0, 1000);
        let release = rec
            .events
            .iter()
            .find_map(|e| match e {
                Event::Release { t, .. } => Some(*t),
                _ => None,
            })
            .unwrap_or_else(|| panic!("{name}: no release"));
        for k in 0..=40 {
            // From 1e-12 after it (runs that end sooner may end before their own release:
            // its time moves by some 1e-14 with the steps) to 1e-3.
            let t_end = release * (1.0 + 10f64.powf(-12.0 + 9.0 * k as f64 / 40.0));
            let (rec, stats) = run(t_end, 100);
            assert_eq!(stats.stop, Stop::Completed, "{name}, t_end {t_end}");
            assert_eq!(stats.t_end, t_end, "{name}");
            let kinds: Vec<&str> = rec.events.iter().map(|e| e.kind()).collect();
            assert_eq!(kinds, ["stick", "release"], "{name}, t_end {t_end}");
            checked += 1;
        }
    }
    assert_eq!(checked, 24 * 41);
}

/// The ball of [`FloorAndCeiling`] (its stops and impact laws) pushed up by a spring `k x`
/// as well: over a flight from the floor at speed `v` the acceleration `-g + k x` weakens (a
/// positive jerk `k v`), so the flight rises above `v²/(2g)`, to `(g - √(g² - k v²)) / k`.
/// Its series is exact (a linear equation).
#[derive(Debug, Clone, Copy)]
struct SprungUnderCeiling {
    stops: FloorAndCeiling,
    k: f64,
}

impl Parameters for SprungUnderCeiling {
    fn param_names(&self) -> &'static [&'static str] {
        &[]
    }
    fn param(&self, name: &str) -> Result<f64, Error> {
        Err(Error::InvalidState(name.into()))
    }
    fn with_param(&self, name: &str, _value: f64) -> Result<Self, Error> {
        Err(Error::InvalidState(name.into()))
    }
}

impl VectorField<2> for SprungUnderCeiling {
    fn name(&self) -> &'static str {
        "sprung-ball-under-ceiling"
    }
    fn state_names(&self) -> [&'static str; 2] {
        ["x", "v"]
    }
    fn rhs(&self, y: &[f64; 2]) -> [f64; 2] {
        [y[1], -self.stops.inner.g + self.k * y[0]]
    }
    fn jacobian(&self, _y: &[f64; 2]) -> [[f64; 2]; 2] {
        [[0.0, 1.0], [self.k, 0.0]]
    }
}

impl ImpactingSystem<2> for SprungUnderCeiling {
    const POS: usize = 0;
    const VEL: usize = 1;
    fn impact(&self, y: &[f64; 2]) -> [f64; 2] {
        self.stops.impact(y)
    }
    fn impact_jacobian(&self, y: &[f64; 2]) -> [[f64; 2]; 2] {
        self.stops.impact_jacobian(y)
    }
    fn stuck_rhs(&self, y: &[f64; 2]) -> [f64; 2] {
        self.stops.stuck_rhs(y)
    }
    fn stops(&self) -> usize {
        self.stops.stops()
    }
    fn stop_bound(&self, k: usize) -> Bound {
        self.stops.stop_bound(k)
    }
    fn stop_impact(&self, k: usize, y: &[f64; 2]) -> [f64; 2] {
        self.stops.stop_impact(k, y)
    }
    fn stop_impact_jacobian(&self, k: usize, y: &[f64; 2]) -> [[f64; 2]; 2] {
        self.stops.stop_impact_jacobian(k, y)
    }
    fn stop_rhs(&self, k: usize, y: &[f64; 2]) -> [f64; 2] {
        self.stops.stop_rhs(k, y)
    }
    fn taylor<const K: usize>(&self, y: &[f64; 2], c: &mut [[f64; 2]; K]) -> bool {
        // x' = v, v' = -g + k x, term by term.
        for j in 0..K {
            c[j] = if j == 0 {
                *y
            } else {
                let n = j as f64;
                let force = if j == 1 { -self.stops.inner.g } else { 0.0 };
                [c[j - 1][1] / n, (force + self.k * c[j - 1][0]) / n]
            };
        }
        true
    }
}

#[test]
fn flights_lifted_by_their_jerk_into_the_ceiling_are_not_summed_as_chatter() {
    // Rebounding from the floor at v1 with k v1² = ρ g², the flight rises to
    // 2 (1 − √(1 − ρ)) / ρ times v1²/(2g), above the ceiling placed at 0.9 or 0.97 of that
    // rise. The chatter map sees the floor alone, so it may only be tried where the rise
    // bound, jerk term included, clears the ceiling; without the jerk term (or with it
    // subtracted) these flights would be summed through the ceiling. Summed chatter must
    // give the events of resolved chatter, stop by stop, up to the last ceiling impact.
    let g = 1.0f64;
    let mut checked = 0;
    for v1 in [1e-3, 1e-2, 0.1] {
        for rho in [0.15, 0.3, 0.45, 0.6] {
            for (r, e) in [(0.8, 0.5), (0.9, 0.9)] {
                for share in [0.9, 0.97] {
                    let k = rho * g * g / (v1 * v1);
                    let rise = (g - (g * g - k * v1 * v1).sqrt()) / k;
                    let h = share * rise;
                    let model = SprungUnderCeiling {
                        stops: FloorAndCeiling {
                            inner: Ceiling { g, e, h },
                            r,
                        },
                        k,
                    };
                    // Thrown down from just above the floor to land at w = v1 / r:
                    // w² = w0² + 2 g x0 − k x0².
                    let w = v1 / r;
                    let x0 = 1e-3 * h;
                    let w0 = (w * w - 2.0 * g * x0 + k * x0 * x0).sqrt();
                    let t_end = 200.0 * v1 / g;
                    let case = format!("v1 {v1}, ρ {rho}, r {r}, e {e}, h {share} of the rise");
                    let (want, _) = record(&model, resolved(1e-12), [x0, -w0], t_end);
                    let (got, _) = record(&model, summed(1e-12, 1e-12), [x0, -w0], t_end);
                    let (want, got) = (impacts(&want), impacts(&got));
                    let last = want
                        .iter()
                        .rposition(|(_, before, _)| before[0] == h)
                        .unwrap_or_else(|| panic!("{case}: the ceiling is reached"));
                    assert!(
                        got.len() > last,
                        "{case}: {} impacts of {}",
                        got.len(),
                        last + 1
                    );
                    for (i, (a, b)) in got.iter().zip(&want).take(last + 2).enumerate() {
                        assert_eq!(a.1[0], b.1[0], "{case}: impact {i} on another stop");
                        assert!(
                            (a.0 - b.0).abs() <= 1e-9 * b.0,
                            "{case}: impact {i} at {}, resolved {}",
                            a.0,
                            b.0
                        );
                    }
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 48);
}

#[test]
fn settling_ends_a_run_at_rest_on_an_upper_stop_but_not_on_the_seat() {
    // The same bouncing ball, its gravity pointing into the floor or into the ceiling:
    // coming to rest on the ceiling (a pseudo-equilibrium) settles the run with settle_tol,
    // at the first step end held after its impacts accumulate; at rest on the seat it is held
    // to the end time.
    let o = SimOptions {
        settle_tol: Some(1e-9),
        sampling: poppet::sim::Sampling::Steps,
        ..SimOptions::default()
    };
    for drop in [0.05, 0.3, 1.0, 2.5] {
        for e in [0.2, 0.5, 0.8] {
            let inner = Ceiling {
                g: 9.81,
                e,
                h: 10.0,
            };
            let ball = BouncingBall::new(9.81, e).unwrap();
            let rest = ball.accumulation_time(drop);
            let (rec, up) = record(&inner, o, [10.0 - drop, 0.0], 50.0);
            assert_eq!(up.stop, Stop::Settled, "drop {drop}, e {e}");
            assert_eq!(up.y_end, [10.0, 0.0]);
            // At the end of the first step held (the held field is zero there).
            let (stuck, _, err) = first_stick(&rec).unwrap();
            assert!((stuck - rest).abs() <= err + 1e-12 * rest);
            let after: Vec<_> = rec.samples.iter().filter(|(t, _)| *t > stuck).collect();
            assert_eq!(after.len(), 1, "drop {drop}, e {e}: {after:?}");
            assert_eq!(*after[0], (up.t_end, [10.0, 0.0]));
            let floor = FloorAndCeiling { inner, r: e };
            let (_, down) = record(&floor, o, [drop, 0.0], 50.0);
            assert_eq!((down.stop, down.t_end), (Stop::Completed, 50.0));
            assert_eq!(down.y_end, [0.0, 0.0]);
        }
    }
}

/// The upper stop is accepted from `MIN_LIFT` to `MAX_LIFT` and refused outside, over a grid
/// of 400 values spanning 1e-12 to 1e12 (both ends and a few ulps either side included).
#[test]
fn an_upper_stop_is_accepted_exactly_within_its_range() {
    use poppet::valve::model::{MAX_LIFT, MIN_LIFT};
    let base = poppet::valve::ValveParams::default();
    let mut values: Vec<f64> = (0..400)
        .map(|i| 10f64.powf(-12.0 + 24.0 * i as f64 / 399.0))
        .collect();
    for edge in [MIN_LIFT, MAX_LIFT] {
        let b = edge.to_bits();
        values.extend([b - 2, b - 1, b, b + 1, b + 2].map(f64::from_bits));
    }
    for y in values {
        let ok = base.with_lift_max(y).is_ok();
        assert_eq!(ok, (MIN_LIFT..=MAX_LIFT).contains(&y), "lift_max = {y:e}");
    }
}

/// Low stops far below the equilibrium lift: the pinned pressure (q / y_max)² lies far above
/// δ, and the model's bound on states admits it. Over stops from 0.01 to 0.5 and flows from
/// just above the pinned border q = y_max √(y_max + δ) to 40 times it, a run from the default
/// start settles pinned at the closed-form pressure.
#[test]
fn a_low_stop_pins_the_valve_at_its_closed_form_pressure() {
    use poppet::sweep::{attractor, Class};
    let mut checked = 0;
    for top in [0.01f64, 0.03, 0.05, 0.1, 0.5] {
        let delta = 10.0;
        let border = top * (top + delta).sqrt();
        for i in 0..12 {
            let q = border * (1.05 + 39.0 * i as f64 / 11.0);
            let v = Valve::new(ValveParams {
                q,
                delta,
                lift_max: Some(top),
                ..ValveParams::default()
            })
            .unwrap();
            // Held on the stop the pressure relaxes at the rate β y_max / (2 √p): thirty
            // of its time constants of transient.
            let exact = (q / top).powi(2);
            let relax = 2.0 * exact.sqrt() / (v.p.beta * top);
            let window = WindowSettings {
                transient: 30.0 * relax,
                ..WindowSettings::default()
            };
            let a = attractor(
                &v,
                v.default_start(),
                &SimOptions::at_tolerance(1e-10),
                &window,
            )
            .unwrap_or_else(|e| panic!("stop {top}, q {q}: {e}"));
            assert_eq!(a.class, Class::Pinned, "stop {top}, q {q}");
            assert!(
                (a.y_end[2] - exact).abs() <= 1e-6 * exact,
                "stop {top}, q {q}: {} vs {exact}",
                a.y_end[2]
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 60);
}
