//! Pseudo-arclength continuation: tangent predictor, Newton corrector on the hyperplane
//! orthogonal to the tangent, adaptive step, bounds on unknowns, and events (sign changes of
//! monitors, folds) located on the branch by the Illinois root finder in arclength.

use super::branch::{Branch, BranchStop, Point, SpecialPoint};
use super::problem::ZeroProblem;
use super::Special;
use crate::Error;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// Settings of a continuation run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settings {
    /// First step length (arclength).
    pub step: f64,
    /// Smallest step before the run stops.
    pub min_step: f64,
    /// Largest step.
    pub max_step: f64,
    /// Largest number of points.
    pub max_points: usize,
    /// Newton tolerance on the correction and the residual.
    pub newton_tol: f64,
    /// Newton iterations allowed per correction.
    pub newton_max_iter: usize,
    /// Events are located to this fraction of the step in arclength.
    pub event_tol: f64,
    /// Bounds `(index, low, high)` on unknowns: the branch ends where it leaves them.
    pub bounds: Vec<(usize, f64, f64)>,
    /// Report and locate folds with respect to this unknown (a sign change of its tangent
    /// component).
    pub fold: Option<usize>,
    /// Events at which the branch ends (the located point is its last).
    pub stop_at: Vec<Special>,
    /// Checked before every point: past its deadline, or once cancelled, the branch ends with
    /// [`BranchStop::Interrupted`] and keeps the points it has.
    #[serde(skip)]
    pub watch: Watch,
}

/// A deadline and a cancellation flag that long computations check between steps.
#[derive(Debug, Clone, Default)]
pub struct Watch {
    /// Stop once this instant has passed.
    pub deadline: Option<std::time::Instant>,
    /// Stop once this flag is raised.
    pub cancel: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

impl Watch {
    /// Whether the computation must stop now.
    pub fn stopped(&self) -> bool {
        self.deadline
            .is_some_and(|t| std::time::Instant::now() >= t)
            || self
                .cancel
                .as_ref()
                .is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed))
    }
}

/// Watches compare equal: they are not part of a computation's settings.
impl PartialEq for Watch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            step: 0.01,
            min_step: 1e-9,
            max_step: 0.5,
            max_points: 10_000,
            newton_tol: 1e-11,
            newton_max_iter: 12,
            event_tol: 1e-12,
            bounds: Vec::new(),
            fold: None,
            stop_at: Vec::new(),
            watch: Watch::default(),
        }
    }
}

impl Settings {
    /// The default settings with the largest step a fiftieth of the range `|to - from|` (at
    /// least `floor`): a branch over any range gets about fifty points or more. Valid for every
    /// range: the first step is the default one or the largest, whichever is smaller, and
    /// neither falls below the smallest step.
    pub fn spanning(from: f64, to: f64, floor: f64) -> Settings {
        Settings::with_largest_step((to - from).abs() / 50.0, floor)
    }

    /// The default settings with the largest step `max_step` (at least `floor`, and at least
    /// the smallest step; a non-finite value gives the default), the first step lowered to it
    /// where the default would exceed it. Always valid.
    pub fn with_largest_step(max_step: f64, floor: f64) -> Settings {
        let d = Settings::default();
        let floor = if floor.is_finite() { floor } else { 0.0 };
        let largest = if max_step.is_finite() {
            max_step.max(floor).max(d.min_step)
        } else {
            d.max_step
        };
        Settings {
            step: d.step.min(largest),
            max_step: largest,
            ..d
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<(), Error> {
        let positive = |n: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::setting(n, v, "must be finite and > 0"))
            }
        };
        positive("step", self.step)?;
        positive("min_step", self.min_step)?;
        positive("max_step", self.max_step)?;
        positive("newton_tol", self.newton_tol)?;
        positive("event_tol", self.event_tol)?;
        if self.min_step > self.step || self.step > self.max_step {
            return Err(Error::setting(
                "step",
                self.step,
                "need min_step <= step <= max_step",
            ));
        }
        for &(_, lo, hi) in &self.bounds {
            if lo.is_nan() || hi.is_nan() || lo >= hi {
                return Err(Error::setting("bounds", lo, "need low < high"));
            }
        }
        Ok(())
    }
}

fn not_converged() -> Error {
    Error::NoConvergence("Newton corrector did not converge".into())
}

/// Newton's method for `F(x) = 0` on the hyperplane `t · (x - x_pred) = 0`. Returns the
/// solution and the iterations used.
pub fn correct<P: ZeroProblem + ?Sized>(
    p: &P,
    x_pred: &DVector<f64>,
    t: &DVector<f64>,
    s: &Settings,
) -> Result<(DVector<f64>, usize), Error> {
    newton(p, x_pred, t, None, s)
}

/// Newton's method on the hyperplane `t · (x - x_pred) = 0`; `pin` holds one unknown exactly
/// at a value (for boundary points, where a step past the bound may leave the domain).
fn newton<P: ZeroProblem + ?Sized>(
    p: &P,
    x_pred: &DVector<f64>,
    t: &DVector<f64>,
    pin: Option<(usize, f64)>,
    s: &Settings,
) -> Result<(DVector<f64>, usize), Error> {
    let n = p.equations();
    let m = n + 1;
    let mut x = x_pred.clone();
    for it in 1..=s.newton_max_iter {
        let f = p.residual(&x)?;
        let jac = p.jacobian(&x)?;
        let mut a = DMatrix::zeros(m, m);
        a.view_mut((0, 0), (n, m)).copy_from(&jac);
        a.set_row(n, &t.transpose());
        let mut r = DVector::zeros(m);
        r.rows_mut(0, n).copy_from(&f);
        r[n] = t.dot(&(&x - x_pred));
        let dx = a.lu().solve(&r).ok_or_else(not_converged)?;
        x -= &dx;
        if let Some((i, v)) = pin {
            x[i] = v;
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(not_converged());
        }
        let scale = 1.0 + x.amax();
        if dx.amax() <= s.newton_tol * scale && f.amax() <= 1e3 * s.newton_tol * scale {
            // One more residual check at the corrected point.
            let f = p.residual(&x)?;
            if f.amax() <= 1e3 * s.newton_tol * scale {
                return Ok((x, it));
            }
        }
    }
    Err(not_converged())
}

/// Unit tangent at a solution, oriented along `prev` (or by a null vector if none).
fn tangent<P: ZeroProblem + ?Sized>(
    p: &P,
    x: &DVector<f64>,
    prev: &DVector<f64>,
) -> Result<DVector<f64>, Error> {
    let n = p.equations();
    let m = n + 1;
    let jac = p.jacobian(x)?;
    let mut a = DMatrix::zeros(m, m);
    a.view_mut((0, 0), (n, m)).copy_from(&jac);
    a.set_row(n, &prev.transpose());
    let mut e = DVector::zeros(m);
    e[n] = 1.0;
    let t = match a.lu().solve(&e) {
        Some(t) if t.iter().all(|v| v.is_finite()) && t.norm() > 0.0 => t,
        _ => {
            // The bordered matrix is singular: take the null vector of J from its SVD.
            let svd = jac.clone().svd(false, true);
            let vt = svd.v_t.ok_or_else(not_converged)?;
            let (k, _) =
                svd.singular_values
                    .iter()
                    .enumerate()
                    .fold(
                        (0, f64::INFINITY),
                        |b, (i, v)| if *v < b.1 { (i, *v) } else { b },
                    );
            let k = if vt.nrows() > n { n } else { k };
            vt.row(k.min(vt.nrows() - 1)).transpose()
        }
    };
    let mut t = t.normalize();
    if t.dot(prev) < 0.0 {
        t = -t;
    }
    Ok(t)
}

struct Eval {
    x: DVector<f64>,
    t: DVector<f64>,
    monitors: Vec<f64>,
}

fn evaluate<P: ZeroProblem + ?Sized>(
    p: &P,
    x: DVector<f64>,
    t_prev: &DVector<f64>,
    s: &Settings,
) -> Result<Eval, Error> {
    let t = tangent(p, &x, t_prev)?;
    let mut monitors = p.monitors(&x)?;
    if let Some(i) = s.fold {
        monitors.push(t[i]);
    }
    Ok(Eval { x, t, monitors })
}

/// A located sign change: its arclength from the step's start, the point, and whether `g`
/// went through zero there (or jumped across it).
struct Located {
    sigma: f64,
    at: Eval,
    genuine: bool,
}

/// Located sign changes whose `|g|` on both sides of the final bracket exceeds this fraction
/// of the larger `|g|` at the step's ends are jumps, not zeros: a continuous `g` is small
/// on both sides of a bracket a `1e-12`th of the step wide (even like a cube root), while
/// across a pole or a step both sides stay large.
const JUMP_RATIO: f64 = 0.1;

/// Locates the zero of `g` along the step from `x0` (tangent `t0`) in arclength `(0, h)`,
/// where `g(0)` and `g(h)` have opposite signs. A sign change by a jump (a pole, or a step
/// where an impact appears or the map's Jacobian blows up) is located too but marked not
/// genuine.
fn locate<P: ZeroProblem + ?Sized>(
    p: &P,
    start: &Eval,
    h: f64,
    (g0, g1): (f64, f64),
    g: &dyn Fn(&Eval) -> f64,
    s: &Settings,
) -> Result<Located, Error> {
    let (x0, t0) = (&start.x, &start.t);
    let at = |sigma: f64| -> Result<Eval, Error> {
        let xp = x0 + t0 * sigma;
        let (x, _) = correct(p, &xp, t0, s)?;
        evaluate(p, x, t0, s)
    };
    let (mut a, mut b, mut fa, mut fb) = (0.0, h, g0, g1);
    // The values of g at the bracket's ends (fa, fb are scaled down by the Illinois rule).
    let (mut ga, mut gb) = (g0, g1);
    let mut best = None;
    let mut side = 0;
    let mut zero = false;
    for _ in 0..80 {
        let sigma = if fb != fa {
            (a * fb - b * fa) / (fb - fa)
        } else {
            0.5 * (a + b)
        };
        let sigma = if sigma > a && sigma < b {
            sigma
        } else {
            0.5 * (a + b)
        };
        let e = at(sigma)?;
        let fx = g(&e);
        best = Some((sigma, e));
        if fx == 0.0 {
            zero = true;
            break;
        }
        if (b - a).abs() <= s.event_tol * h.max(1e-300) {
            break;
        }
        if (fx > 0.0) == (fa > 0.0) {
            a = sigma;
            fa = fx;
            ga = fx;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            b = sigma;
            fb = fx;
            gb = fx;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
        if (b - a).abs() <= s.event_tol * h {
            break;
        }
    }
    let (sigma, at) = best.ok_or_else(not_converged)?;
    let genuine = zero || ga.abs().max(gb.abs()) <= JUMP_RATIO * g0.abs().max(g1.abs());
    Ok(Located { sigma, at, genuine })
}

/// Events between two consecutive points: sign changes of monitors (and of the fold
/// component) through zero, each located on the branch, in arclength order. Sign changes
/// by a jump are no events.
fn events_between<P: ZeroProblem + ?Sized>(
    p: &P,
    a: &Eval,
    b: &Eval,
    h: f64,
    names: &[Special],
    s: &Settings,
) -> Vec<(f64, Special, Eval)> {
    let mut events = Vec::new();
    for (i, name) in names.iter().enumerate() {
        let (g0, g1) = (a.monitors[i], b.monitors[i]);
        if g0.is_finite() && g1.is_finite() && g0 != 0.0 && g1 != 0.0 && (g0 > 0.0) != (g1 > 0.0) {
            let g = move |e: &Eval| e.monitors[i];
            // A monitor that jumps across zero (a fold or doubling test function through a
            // pole of the map's Jacobian, or an impact appearing) marks no special point.
            if let Ok(Located {
                sigma,
                at,
                genuine: true,
            }) = locate(p, a, h, (g0, g1), &g, s)
            {
                events.push((sigma, *name, at));
            }
        }
    }
    events.sort_by(|x, y| x.0.total_cmp(&y.0));
    events
}

/// Continues the solution curve of `p` from near `x0`, leaving in the direction `direction`.
/// The start is first corrected onto the curve on the hyperplane through `x0` orthogonal to
/// `direction`.
pub fn continuation<P: ZeroProblem + ?Sized>(
    p: &P,
    x0: &DVector<f64>,
    direction: &DVector<f64>,
    s: &Settings,
) -> Result<Branch, Error> {
    s.validate()?;
    let m = p.equations() + 1;
    if x0.len() != m || direction.len() != m || direction.norm() == 0.0 {
        return Err(Error::setting(
            "x0",
            x0.len() as f64,
            "start and direction need n + 1 components",
        ));
    }
    let d = direction.normalize();
    let (x, _) = correct(p, x0, &d, s)?;
    let mut cur = evaluate(p, x, &d, s)?;
    let mut names: Vec<Special> = p.monitor_names();
    if s.fold.is_some() {
        names.push(Special::Fold);
    }
    let mut branch = Branch {
        unknowns: p.unknown_names(),
        monitor_names: names.clone(),
        points: Vec::new(),
        special: Vec::new(),
        stop: BranchStop::MaxPoints,
    };
    let push = |b: &mut Branch, e: &Eval, arc: f64, label: Option<Special>| {
        if let Some(l) = &label {
            b.special.push(SpecialPoint {
                kind: *l,
                index: b.points.len(),
                x: e.x.iter().copied().collect(),
            });
        }
        b.points.push(Point {
            x: e.x.iter().copied().collect(),
            tangent: e.t.iter().copied().collect(),
            monitors: e.monitors.clone(),
            s: arc,
            label,
        });
    };
    push(&mut branch, &cur, 0.0, None);
    let mut arc = 0.0;
    let mut h = s.step;
    while branch.points.len() < s.max_points {
        if s.watch.stopped() {
            branch.stop = BranchStop::Interrupted;
            return Ok(branch);
        }
        let xp = &cur.x + &cur.t * h;
        // A predictor past a bound: land on the bound exactly and end the branch there.
        if let Some(&(idx, lo, hi)) = s
            .bounds
            .iter()
            .find(|(i, lo, hi)| xp[*i] < *lo || xp[*i] > *hi)
        {
            let bound = if xp[idx] < lo { lo } else { hi };
            let sigma = (bound - cur.x[idx]) / cur.t[idx];
            if sigma > 0.0 && sigma <= h {
                let mut xb = &cur.x + &cur.t * sigma;
                xb[idx] = bound;
                let mut e = DVector::zeros(m);
                e[idx] = 1.0;
                let end = newton(p, &xb, &e, Some((idx, bound)), s)
                    .and_then(|(x, _)| evaluate(p, x, &cur.t, s));
                if let Ok(end) = end {
                    // The bound point is solved with the bound pinned, off the hyperplane at
                    // sigma where the events are located: measured along the tangent, it
                    // lies on the hyperplane at `reach`, and an event between the two (the
                    // curve bending before the bound) is bracketed. (With `sigma` a doubling
                    // 10⁻⁵ below the bound was put at the end of the bracket, its multiplier
                    // −0.999993.)
                    let reach = (&end.x - &cur.x).dot(&cur.t);
                    let reach = if reach > 0.0 { reach } else { sigma };
                    for (sg, name, ev) in events_between(p, &cur, &end, reach, &names, s) {
                        push(&mut branch, &ev, arc + sg, Some(name));
                    }
                    push(&mut branch, &end, arc + reach, Some(Special::Boundary));
                    branch.stop = BranchStop::Boundary;
                    return Ok(branch);
                }
                h = 0.5 * sigma;
                if h < s.min_step {
                    branch.stop = BranchStop::StepTooSmall;
                    return Ok(branch);
                }
                continue;
            }
        }
        let next =
            correct(p, &xp, &cur.t, s).and_then(|(x, it)| Ok((evaluate(p, x, &cur.t, s)?, it)));
        let (next, iters) = match next {
            Ok(v) => v,
            Err(_) => {
                h *= 0.5;
                if h < s.min_step {
                    branch.stop = BranchStop::StepTooSmall;
                    return Ok(branch);
                }
                continue;
            }
        };
        // A bound crossed: locate the boundary point and end there.
        if let Some(&(idx, lo, hi)) = s
            .bounds
            .iter()
            .find(|(i, lo, hi)| next.x[*i] < *lo || next.x[*i] > *hi)
        {
            let bound = if next.x[idx] < lo { lo } else { hi };
            let g = move |e: &Eval| e.x[idx] - bound;
            let Located { sigma, at: e, .. } = locate(p, &cur, h, (g(&cur), g(&next)), &g, s)?;
            push(&mut branch, &e, arc + sigma, Some(Special::Boundary));
            branch.stop = BranchStop::Boundary;
            return Ok(branch);
        }
        for (sigma, name, e) in events_between(p, &cur, &next, h, &names, s) {
            let stop = s.stop_at.contains(&name);
            push(&mut branch, &e, arc + sigma, Some(name));
            if stop {
                branch.stop = BranchStop::Event;
                return Ok(branch);
            }
        }
        arc += h;
        push(&mut branch, &next, arc, None);
        cur = next;
        h = if iters <= 3 {
            (h * 1.5).min(s.max_step)
        } else if iters >= 7 {
            (h * 0.6).max(s.min_step)
        } else {
            h
        };
    }
    Ok(branch)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The line `x0 = x1` with monitors that change sign at x1 = 0.3 through a pole, at 0.5
    /// by a step (from 1 to −0.001), at 0.7 through zero like a cube root, and at 0.9
    /// linearly.
    struct Line;

    impl ZeroProblem for Line {
        fn equations(&self) -> usize {
            1
        }
        fn unknown_names(&self) -> Vec<String> {
            vec!["x0".into(), "x1".into()]
        }
        fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>, Error> {
            Ok(DVector::from_element(1, x[0] - x[1]))
        }
        fn monitor_names(&self) -> Vec<Special> {
            vec![
                Special::Fold,
                Special::PeriodDoubling,
                Special::Torus,
                Special::Hopf,
            ]
        }
        fn monitors(&self, x: &DVector<f64>) -> Result<Vec<f64>, Error> {
            let u = x[1];
            Ok(vec![
                1.0 / (u - 0.3),
                if u < 0.5 { 1.0 } else { -0.001 },
                (u - 0.7).cbrt(),
                u - 0.9,
            ])
        }
    }

    #[test]
    fn sign_changes_by_a_jump_are_no_events_and_zeros_are_located() {
        let s = Settings {
            bounds: vec![(1, -1.0, 1.0)],
            max_step: 0.05,
            ..Settings::default()
        };
        let x0 = DVector::from_vec(vec![0.0, 0.0]);
        let dir = DVector::from_vec(vec![1.0, 1.0]);
        let b = continuation(&Line, &x0, &dir, &s).unwrap();
        let found: Vec<(Special, f64)> = b
            .special
            .iter()
            .map(|p| (p.kind, p.x[1]))
            .filter(|(k, _)| *k != Special::Boundary)
            .collect();
        assert_eq!(found.len(), 2, "{found:?}");
        assert_eq!(found[0].0, Special::Torus);
        assert!((found[0].1 - 0.7).abs() < 1e-9, "{found:?}");
        assert_eq!(found[1].0, Special::Hopf);
        assert!((found[1].1 - 0.9).abs() < 1e-12, "{found:?}");
    }

    /// The unit circle `x0² + x1² = 1`: two folds in x1 per turn.
    struct Circle;

    impl ZeroProblem for Circle {
        fn equations(&self) -> usize {
            1
        }
        fn unknown_names(&self) -> Vec<String> {
            vec!["x0".into(), "x1".into()]
        }
        fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>, Error> {
            Ok(DVector::from_element(1, x[0] * x[0] + x[1] * x[1] - 1.0))
        }
    }

    /// The unit circle with a monitor that crosses zero at `x1 = m`.
    struct CircleCrossing {
        m: f64,
    }

    impl ZeroProblem for CircleCrossing {
        fn equations(&self) -> usize {
            1
        }
        fn unknown_names(&self) -> Vec<String> {
            vec!["x0".into(), "x1".into()]
        }
        fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>, Error> {
            Circle.residual(x)
        }
        fn monitor_names(&self) -> Vec<Special> {
            vec![Special::Torus]
        }
        fn monitors(&self, x: &DVector<f64>) -> Result<Vec<f64>, Error> {
            Ok(vec![x[1] - self.m])
        }
    }

    #[test]
    fn an_event_just_before_a_bound_within_the_same_step_is_located_exactly() {
        // Up the circle from (1, 0) to a bound on x1 at b, with an event at b - d: where the
        // step that reaches the bound also holds the event, the curve bends between the
        // tangent's point at the bound's arclength and the bound, and the event must still be
        // bracketed and located (it was put at the end of the bracket, d off).
        let mut checked = 0;
        for i in 0..40 {
            let b = 0.2 + 0.7 * i as f64 / 39.0;
            for k in 2..=8 {
                let d = 10f64.powi(-k);
                let s = Settings {
                    max_step: 0.1,
                    step: 0.1,
                    bounds: vec![(1, -2.0, b)],
                    ..Settings::default()
                };
                let p = CircleCrossing { m: b - d };
                let x0 = DVector::from_vec(vec![1.0, 0.0]);
                let dir = DVector::from_vec(vec![0.0, 1.0]);
                let br = continuation(&p, &x0, &dir, &s).unwrap();
                assert_eq!(br.stop, BranchStop::Boundary, "b {b}, d {d:e}");
                let ev: Vec<f64> = br
                    .points
                    .iter()
                    .filter(|q| q.label == Some(Special::Torus))
                    .map(|q| q.x[1])
                    .collect();
                assert_eq!(ev.len(), 1, "b {b}, d {d:e}: {ev:?}");
                assert!(
                    (ev[0] - (b - d)).abs() <= 1e-11,
                    "b {b}, d {d:e}: event at {} for {}",
                    ev[0],
                    b - d
                );
                // In arclength order, the bound last.
                let last = br.points.last().unwrap();
                assert_eq!(last.label, Some(Special::Boundary));
                assert!((last.x[1] - b).abs() <= 1e-12, "b {b}");
                checked += 1;
            }
        }
        assert_eq!(checked, 280);
    }

    #[test]
    fn the_branch_goes_on_through_a_fold_in_its_direction() {
        // From (1, 0) upwards: the angle grows through both folds (x1 = ±1), located there,
        // and on, never turning back where the tangent's sign is ambiguous. The arclength is
        // the angle turned (each secant step of length h ≤ 0.1 reaches an angle atan h, short
        // of h by h³/3: under 0.4% here), folds included in order.
        let s = Settings {
            max_step: 0.1,
            step: 0.05,
            max_points: 120,
            fold: Some(1),
            ..Settings::default()
        };
        let x0 = DVector::from_vec(vec![1.0, 0.0]);
        let dir = DVector::from_vec(vec![0.0, 1.0]);
        let b = continuation(&Circle, &x0, &dir, &s).unwrap();
        let folds: Vec<&Point> = b
            .points
            .iter()
            .filter(|p| p.label == Some(Special::Fold))
            .collect();
        assert!(folds.len() >= 2, "{} folds", folds.len());
        for f in &folds {
            assert!((f.x[1].abs() - 1.0).abs() < 1e-6, "fold at {:?}", f.x);
        }
        let mut last = 0.0;
        let mut turned = 0.0;
        for p in &b.points {
            let angle = p.x[1].atan2(p.x[0]);
            let mut d = angle - last;
            if d < -std::f64::consts::PI {
                d += 2.0 * std::f64::consts::PI;
            }
            assert!(d >= 0.0, "turned back at {:?} ({d})", p.x);
            turned += d;
            last = angle;
            assert!(
                (p.s - turned).abs() <= 4e-3 * turned + 1e-12,
                "arclength {} at angle {turned}",
                p.s
            );
        }
        assert!(turned > 1.5 * std::f64::consts::PI, "went {turned} round");
    }

    #[test]
    fn spanning_settings_take_a_fiftieth_of_the_range() {
        for (from, to, floor, want) in [
            (0.0, 10.0, 1e-3, 0.2),
            (2.0, 12.0, 1e-3, 0.2),
            (12.0, 2.0, 1e-3, 0.2),
            (1.0, 1.5, 0.05, 0.05),
        ] {
            let got = Settings::spanning(from, to, floor).max_step;
            assert!((got - want).abs() < 1e-15, "{from}..{to}: {got}");
        }
    }

    #[test]
    fn spanning_settings_are_valid_for_every_range() {
        // Ranges from 1e-14 to 1e6 wide (both sides of the 0.5 at which the fiftieth meets the
        // default first step), floors from 0 to 1, and non-finite inputs.
        let mut n = 0;
        for k in -140..=60 {
            let width = 10f64.powf(k as f64 / 10.0);
            for floor in [0.0, 1e-12, 1e-3, 0.01, 1.0, f64::NAN] {
                for from in [0.0, -3.0, 7.5] {
                    let to = from + width;
                    let s = Settings::spanning(from, to, floor);
                    assert!(s.validate().is_ok(), "{width} {floor}: {s:?}");
                    let f = if floor.is_finite() { floor } else { 0.0 };
                    let want = ((to - from) / 50.0).max(f).max(s.min_step);
                    assert!((s.max_step - want).abs() <= 1e-12 * want, "{width}: {s:?}");
                    n += 1;
                }
            }
        }
        assert!(n > 3000);
        for (m, f) in [
            (f64::NAN, 0.0),
            (f64::INFINITY, 0.0),
            (-1.0, 0.0),
            (0.0, 0.0),
        ] {
            let s = Settings::with_largest_step(m, f);
            assert!(s.validate().is_ok(), "{m} {f}: {s:?}");
        }
    }

    #[test]
    fn a_watch_stops_at_its_deadline_or_when_cancelled() {
        use std::sync::atomic::AtomicBool;
        use std::sync::Arc;
        let past = std::time::Instant::now();
        let later = past + std::time::Duration::from_secs(3600);
        let flag = |v: bool| Some(Arc::new(AtomicBool::new(v)));
        for (deadline, cancel, stopped) in [
            (None, None, false),
            (Some(past), None, true),
            (Some(later), None, false),
            (None, flag(true), true),
            (None, flag(false), false),
            (Some(later), flag(true), true),
            (Some(past), flag(false), true),
        ] {
            let w = Watch { deadline, cancel };
            assert_eq!(w.stopped(), stopped, "{w:?}");
        }
    }

    #[test]
    fn a_start_or_direction_of_the_wrong_shape_is_refused() {
        let s = Settings::default();
        let ok = DVector::from_vec(vec![1.0, 0.0]);
        for (x0, dir) in [
            (ok.clone(), DVector::from_vec(vec![0.0, 0.0])),
            (ok.clone(), DVector::from_vec(vec![0.0, 1.0, 0.0])),
            (
                DVector::from_vec(vec![1.0]),
                DVector::from_vec(vec![0.0, 1.0]),
            ),
        ] {
            assert!(
                continuation(&Circle, &x0, &dir, &s).is_err(),
                "{x0:?} {dir:?}"
            );
        }
    }
}
