//! The pressure relief valve of Hős & Champneys (2012), in dimensionless form.
//!
//! State `y = (y1, y2, y3)`: poppet lift, poppet velocity, chamber pressure. While open,
//! `y1' = y2`, `y2' = -κ y2 - (y1 + δ) + y3`, `y3' = β (q - y1 sqrt(y3))`; impact law
//! `y2 -> -r y2` at `y1 = 0`; held on the seat `y3' = β q`, released at `y3 = δ`.
//!
//! An optional upper lift stop `y1 <= y_max` (stop 1) has the impact law `y2 -> -r_stop y2`
//! (`r_stop` defaults to `r`); the poppet is held against it while the net force pushes into
//! it, `y3 > y_max + δ`, and the pressure then follows `y3' = β (q - y_max sqrt(y3))`.

use crate::model::params::{finite, unknown, Parameters};
use crate::model::{Bound, ImpactingSystem, VectorField};
use crate::valve::shape::LiftShape;
use crate::Error;
use serde::{Deserialize, Serialize};

/// Parameters of the valve model. Construct with [`ValveParams::new`] or start from
/// [`ValveParams::default`] (κ = 1.25, β = 20, r = 0.8, δ = 10, q = 2) and vary by name.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ValveParams {
    /// Damping κ >= 0.
    pub kappa: f64,
    /// Spring precompression δ > 0.
    pub delta: f64,
    /// Compressibility β > 0.
    pub beta: f64,
    /// Pump flow rate q >= 0.
    pub q: f64,
    /// Restitution coefficient 0 <= r < 1.
    pub r: f64,
    /// Upper lift stop `y1 <= lift_max` (none by default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_max: Option<f64>,
    /// Restitution at the upper stop, 0 <= r_stop < 1 (`r` when not given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_stop: Option<f64>,
    /// Lift-dependent area and discharge coefficient (none: the paper's model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape: Option<LiftShape>,
}

impl Default for ValveParams {
    fn default() -> Self {
        ValveParams {
            kappa: 1.25,
            delta: 10.0,
            beta: 20.0,
            q: 2.0,
            r: 0.8,
            lift_max: None,
            r_stop: None,
            shape: None,
        }
    }
}

const NAMES: &[&str] = &["kappa", "delta", "beta", "q", "r"];
/// The names of a valve with an upper stop.
const NAMES_STOP: &[&str] = &["kappa", "delta", "beta", "q", "r", "lift_max", "r_stop"];
/// The names of a valve with a lift-dependent area and discharge coefficient.
const NAMES_SHAPE: &[&str] = &[
    "kappa", "delta", "beta", "q", "r", "area1", "area2", "cd1", "cd2",
];
/// The names of a valve with both.
const NAMES_ALL: &[&str] = &[
    "kappa", "delta", "beta", "q", "r", "lift_max", "r_stop", "area1", "area2", "cd1", "cd2",
];

impl ValveParams {
    /// Validated parameters.
    pub fn new(kappa: f64, delta: f64, beta: f64, q: f64, r: f64) -> Result<Self, Error> {
        let p = ValveParams {
            kappa,
            delta,
            beta,
            q,
            r,
            lift_max: None,
            r_stop: None,
            shape: None,
        };
        p.validate()?;
        Ok(p)
    }

    /// The same parameters with an upper lift stop at `lift_max` (validated).
    pub fn with_lift_max(self, lift_max: f64) -> Result<Self, Error> {
        let p = ValveParams {
            lift_max: Some(lift_max),
            ..self
        };
        p.validate()?;
        Ok(p)
    }

    /// The restitution at the upper stop: `r_stop`, or `r` when not given.
    pub fn stop_restitution(&self) -> f64 {
        self.r_stop.unwrap_or(self.r)
    }

    /// Checks every parameter against its valid range: κ in [0, 10⁴], δ in (0, 10⁴],
    /// β in (0, 10⁶], q in [0, 10⁶], r in [0, 1). The upper bounds lie far beyond any valve
    /// (the paper's chart spans δ ≤ 100, q ≤ 50); past them the equilibrium and the flow are
    /// so stiff that Newton's method and the integrator stall.
    pub fn validate(&self) -> Result<(), Error> {
        finite("kappa", self.kappa)?;
        finite("delta", self.delta)?;
        finite("beta", self.beta)?;
        finite("q", self.q)?;
        finite("r", self.r)?;
        for (name, v, max) in [
            ("kappa", self.kappa, MAX_KAPPA),
            ("delta", self.delta, MAX_DELTA),
            ("beta", self.beta, MAX_BETA),
            ("q", self.q, MAX_Q),
        ] {
            if v > max {
                return Err(Error::parameter(
                    name,
                    v,
                    &format!("must be at most {max:e}"),
                ));
            }
        }
        if self.kappa < 0.0 {
            return Err(Error::parameter("kappa", self.kappa, "must be >= 0"));
        }
        if self.delta <= 0.0 {
            return Err(Error::parameter("delta", self.delta, "must be > 0"));
        }
        if self.beta <= 0.0 {
            return Err(Error::parameter("beta", self.beta, "must be > 0"));
        }
        if self.q < 0.0 {
            return Err(Error::parameter("q", self.q, "flow rate must be >= 0"));
        }
        if !(0.0..1.0).contains(&self.r) {
            return Err(Error::parameter(
                "r",
                self.r,
                "restitution must lie in [0, 1)",
            ));
        }
        if let Some(y) = self.lift_max {
            finite("lift_max", y)?;
            if !(MIN_LIFT..=MAX_LIFT).contains(&y) {
                return Err(Error::parameter(
                    "lift_max",
                    y,
                    &format!("the upper stop must lie in [{MIN_LIFT:e}, {MAX_LIFT:e}]"),
                ));
            }
        }
        if let Some(shape) = &self.shape {
            shape.validate()?;
            if let Some(top) = self.lift_max {
                shape.positive_up_to(top)?;
            }
        }
        if let Some(r) = self.r_stop {
            finite("r_stop", r)?;
            if self.lift_max.is_none() {
                return Err(Error::parameter(
                    "r_stop",
                    r,
                    "needs an upper stop (lift_max)",
                ));
            }
            if !(0.0..1.0).contains(&r) {
                return Err(Error::parameter(
                    "r_stop",
                    r,
                    "restitution must lie in [0, 1)",
                ));
            }
        }
        Ok(())
    }
}

/// Largest damping κ accepted.
pub const MAX_KAPPA: f64 = 1e4;
/// Largest precompression δ accepted.
pub const MAX_DELTA: f64 = 1e4;
/// Largest compressibility β accepted.
pub const MAX_BETA: f64 = 1e6;
/// Largest flow rate q accepted.
pub const MAX_Q: f64 = 1e6;
/// Largest upper stop accepted (as large as the state bound allows).
pub const MAX_LIFT: f64 = 1e6;
/// Smallest upper stop accepted: a millionth of the lift scale. Closer to the seat the valve
/// is all but shut, and a run bounces between the stops ever faster (a stop at 1e-100 ran
/// `diagram` for minutes without an end).
pub const MIN_LIFT: f64 = 1e-6;

/// The relief valve model (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Valve {
    /// The (validated) parameters.
    pub p: ValveParams,
}

impl Valve {
    /// A valve with validated parameters. A lift shape with all coefficients zero is the
    /// paper's model and is dropped, so that it runs the paper's code bit for bit.
    pub fn new(mut p: ValveParams) -> Result<Self, Error> {
        p.validate()?;
        if p.shape == Some(LiftShape::default()) {
            p.shape = None;
        }
        Ok(Valve { p })
    }

    /// The start every analysis of a run uses unless told otherwise: a small lift at rest
    /// with the pressure at the opening value, `(0.1, 0, δ)` (the lift no more than half an
    /// upper stop).
    pub fn default_start(&self) -> [f64; 3] {
        let lift = self.p.lift_max.map_or(0.1, |top| 0.1f64.min(0.5 * top));
        [lift, 0.0, self.p.delta]
    }
}

impl Valve {
    /// Closed form of the open-valve equilibrium lift: the root of `y1 sqrt(y1 + δ) = q`
    /// (by Newton's method from an upper bound; the left side is increasing in `y1`). With a
    /// lift-dependent area and discharge, the first root of `D(y1) sqrt((y1 + δ) / A(y1)) = q`
    /// (NaN where there is none below 10⁶).
    pub fn equilibrium_lift(&self) -> f64 {
        let (q, d) = (self.p.q, self.p.delta);
        if q <= 0.0 {
            return 0.0;
        }
        if let Some(sh) = &self.p.shape {
            return shaped_equilibrium_lift(sh, q, d);
        }
        // y1 <= q / sqrt(δ) and y1 <= q^(2/3): start above the root, Newton descends monotonically.
        let mut y = (q / d.sqrt()).min(q.powf(2.0 / 3.0));
        for _ in 0..100 {
            let s = (y + d).sqrt();
            let g = y * s - q;
            let dg = s + y / (2.0 * s);
            let next = y - g / dg;
            if (next - y).abs() <= 1e-16 * y.max(1e-300) {
                return next;
            }
            y = next;
        }
        y
    }
}

impl Parameters for Valve {
    fn param_names(&self) -> &'static [&'static str] {
        match (self.p.lift_max.is_some(), self.p.shape.is_some()) {
            (false, false) => NAMES,
            (true, false) => NAMES_STOP,
            (false, true) => NAMES_SHAPE,
            (true, true) => NAMES_ALL,
        }
    }

    fn param(&self, name: &str) -> Result<f64, Error> {
        let p = &self.p;
        Ok(match name {
            "kappa" => p.kappa,
            "delta" => p.delta,
            "beta" => p.beta,
            "q" => p.q,
            "r" => p.r,
            "lift_max" | "r_stop" if p.lift_max.is_none() => {
                return Err(Error::parameter(
                    name,
                    f64::NAN,
                    "the valve has no upper stop (give lift_max)",
                ))
            }
            "lift_max" => p.lift_max.unwrap_or(f64::INFINITY),
            "r_stop" => p.stop_restitution(),
            "area1" => p.shape.unwrap_or_default().area[0],
            "area2" => p.shape.unwrap_or_default().area[1],
            "cd1" => p.shape.unwrap_or_default().discharge[0],
            "cd2" => p.shape.unwrap_or_default().discharge[1],
            _ => return Err(unknown(name, NAMES_ALL)),
        })
    }

    fn with_param(&self, name: &str, value: f64) -> Result<Self, Error> {
        let mut p = self.p;
        match name {
            "kappa" => p.kappa = value,
            "delta" => p.delta = value,
            "beta" => p.beta = value,
            "q" => p.q = value,
            "r" => p.r = value,
            "lift_max" => p.lift_max = Some(value),
            "r_stop" => p.r_stop = Some(value),
            "area1" | "area2" | "cd1" | "cd2" => {
                let mut sh = p.shape.unwrap_or_default();
                match name {
                    "area1" => sh.area[0] = value,
                    "area2" => sh.area[1] = value,
                    "cd1" => sh.discharge[0] = value,
                    _ => sh.discharge[1] = value,
                }
                p.shape = Some(sh);
            }
            _ => return Err(unknown(name, NAMES_ALL)),
        }
        Valve::new(p)
    }
}

impl VectorField<3> for Valve {
    fn name(&self) -> &'static str {
        "relief-valve"
    }

    fn state_names(&self) -> [&'static str; 3] {
        ["y1", "y2", "y3"]
    }

    #[inline(always)]
    fn rhs(&self, y: &[f64; 3]) -> [f64; 3] {
        let p = &self.p;
        if let Some(sh) = &p.shape {
            return [
                y[1],
                -p.kappa * y[1] - (y[0] + p.delta) + sh.area(y[0])[0] * y[2],
                p.beta * p.q - (p.beta * sh.outflow(y[0])[0]) * y[2].sqrt(),
            ];
        }
        [
            y[1],
            -p.kappa * y[1] - (y[0] + p.delta) + y[2],
            // β q − (β y1) √y3: the square root is the slow operation, so only one
            // multiply-add waits for it.
            p.beta * p.q - (p.beta * y[0]) * y[2].sqrt(),
        ]
    }

    fn jacobian(&self, y: &[f64; 3]) -> [[f64; 3]; 3] {
        let p = &self.p;
        let s = y[2].sqrt();
        if let Some(sh) = &p.shape {
            let a = sh.area(y[0]);
            let d = sh.outflow(y[0]);
            return [
                [0.0, 1.0, 0.0],
                [-1.0 + a[1] * y[2], -p.kappa, a[0]],
                [-p.beta * d[1] * s, 0.0, -p.beta * d[0] / (2.0 * s)],
            ];
        }
        [
            [0.0, 1.0, 0.0],
            [-1.0, -p.kappa, 1.0],
            [-p.beta * s, 0.0, -p.beta * y[0] / (2.0 * s)],
        ]
    }

    #[inline]
    /// 100 (1 + δ + q + p_pinned): a hundred times the scale of the valve's own motion (lift
    /// and pressure are of order δ and q^(2/3); pinned on an upper stop the pressure is
    /// p_pinned = (q / D(y_max))²). Past it the pressure equation is so stiff that
    /// one excursion takes millions of steps.
    fn state_bound(&self) -> f64 {
        // Pinned on an upper stop the pressure settles at (q / D(y_max))², D the outflow
        // opening there (y_max for a constant shape): a state the model reaches, however far
        // above δ it lies for a low stop.
        let pinned = self.p.lift_max.map_or(0.0, |top| {
            let open = self.p.shape.map_or(top, |sh| sh.outflow(top)[0]);
            if open > 0.0 {
                (self.p.q / open).powi(2)
            } else {
                0.0
            }
        });
        1e2 * (1.0 + self.p.delta + self.p.q + pinned)
    }

    fn in_domain(&self, y: &[f64; 3]) -> bool {
        y[0].is_finite() && y[1].is_finite() && y[2].is_finite() && y[2] > 0.0
    }

    fn second(&self, y: &[f64; 3], u: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
        if let Some(sh) = &self.p.shape {
            let (b, s, y3) = (self.p.beta, y[2].sqrt(), y[2]);
            let a = sh.area(y[0]);
            let d = sh.outflow(y[0]);
            let cross = u[0] * v[2] + u[2] * v[0];
            let t11 = -b * d[2] * s;
            let t13 = -b * d[1] / (2.0 * s);
            let t33 = b * d[0] / (4.0 * s * y3);
            return [
                0.0,
                a[2] * y3 * u[0] * v[0] + a[1] * cross,
                t11 * u[0] * v[0] + t13 * cross + t33 * u[2] * v[2],
            ];
        }
        // Only the outflow -β y1 sqrt(y3) is nonlinear.
        let b = self.p.beta;
        let s = y[2].sqrt();
        let f13 = -b / (2.0 * s);
        let f33 = b * y[0] / (4.0 * s * y[2]);
        [
            0.0,
            0.0,
            f13 * (u[0] * v[2] + u[2] * v[0]) + f33 * u[2] * v[2],
        ]
    }

    fn third(&self, y: &[f64; 3], u: &[f64; 3], v: &[f64; 3], w: &[f64; 3]) -> [f64; 3] {
        if let Some(sh) = &self.p.shape {
            let (b, s, y3) = (self.p.beta, y[2].sqrt(), y[2]);
            let a = sh.area(y[0]);
            let d = sh.outflow(y[0]);
            let one_three = u[0] * v[0] * w[2] + u[0] * v[2] * w[0] + u[2] * v[0] * w[0];
            let three_one = u[0] * v[2] * w[2] + u[2] * v[0] * w[2] + u[2] * v[2] * w[0];
            let t111 = -b * d[3] * s;
            let t113 = -b * d[2] / (2.0 * s);
            let t133 = b * d[1] / (4.0 * s * y3);
            let t333 = -3.0 * b * d[0] / (8.0 * s * y3 * y3);
            return [
                0.0,
                a[2] * one_three,
                t111 * u[0] * v[0] * w[0]
                    + t113 * one_three
                    + t133 * three_one
                    + t333 * u[2] * v[2] * w[2],
            ];
        }
        let b = self.p.beta;
        let y3 = y[2];
        let f133 = b / (4.0 * y3 * y3.sqrt());
        let f333 = -3.0 * b * y[0] / (8.0 * y3 * y3 * y3.sqrt());
        let mixed = u[0] * v[2] * w[2] + u[2] * v[0] * w[2] + u[2] * v[2] * w[0];
        [0.0, 0.0, f133 * mixed + f333 * u[2] * v[2] * w[2]]
    }

    fn equilibrium_guess(&self) -> Option<[f64; 3]> {
        let y1 = self.equilibrium_lift();
        let area = self.p.shape.map_or(1.0, |sh| sh.area(y1)[0]);
        (y1.is_finite() && area > 0.0).then(|| [y1, 0.0, (y1 + self.p.delta) / area])
    }
}

impl ImpactingSystem<3> for Valve {
    const POS: usize = 0;
    const VEL: usize = 1;

    fn impact(&self, y: &[f64; 3]) -> [f64; 3] {
        [0.0, -self.p.r * y[1], y[2]]
    }

    fn impact_jacobian(&self, _y: &[f64; 3]) -> [[f64; 3]; 3] {
        [[1.0, 0.0, 0.0], [0.0, -self.p.r, 0.0], [0.0, 0.0, 1.0]]
    }

    fn stuck_rhs(&self, _y: &[f64; 3]) -> [f64; 3] {
        [0.0, 0.0, self.p.beta * self.p.q]
    }

    fn stops(&self) -> usize {
        1 + usize::from(self.p.lift_max.is_some())
    }

    fn stop_bound(&self, k: usize) -> Bound {
        match (k, self.p.lift_max) {
            (1, Some(y)) => Bound::Upper(y),
            _ => Bound::Lower(0.0),
        }
    }

    fn stop_impact(&self, k: usize, y: &[f64; 3]) -> [f64; 3] {
        match (k, self.p.lift_max) {
            (1, Some(top)) => [top, -self.p.stop_restitution() * y[1], y[2]],
            _ => self.impact(y),
        }
    }

    fn stop_impact_jacobian(&self, k: usize, y: &[f64; 3]) -> [[f64; 3]; 3] {
        match k {
            1 => [
                [1.0, 0.0, 0.0],
                [0.0, -self.p.stop_restitution(), 0.0],
                [0.0, 0.0, 1.0],
            ],
            _ => self.impact_jacobian(y),
        }
    }

    fn stop_rhs(&self, k: usize, y: &[f64; 3]) -> [f64; 3] {
        match (k, self.p.lift_max) {
            (1, Some(top)) => {
                let out = self.p.shape.map_or(top, |sh| sh.outflow(top)[0]);
                [0.0, 0.0, self.p.beta * (self.p.q - out * y[2].sqrt())]
            }
            _ => self.stuck_rhs(y),
        }
    }

    fn taylor<const K: usize>(&self, y: &[f64; 3], c: &mut [[f64; 3]; K]) -> bool {
        // Series arithmetic: s = sqrt(y3) from s² = y3, then the outflow from the product
        // y1·s. K is a constant, so the loops unroll. Each new coefficient of s waits on the
        // one before; the recursion is rearranged so that only one multiply-add is on that
        // chain: with c3_k = -β prod_{k-1} / k and prod_{k-1} = P_{k-1} + x_0 s_{k-1} (P the
        // older terms), s_k = (c3_k - cross_k) / (2 s_0) = α_k s_{k-1} + γ_k, where γ_k holds
        // everything computed before s_{k-1} (the chatter map calls this on every flight;
        // evaluating c3_k first and s_k from it put four operations on the chain, 1.1-1.6
        // times slower for 7-21 coefficients).
        if K == 0 || y[2].is_nan() || y[2] <= 0.0 {
            return false;
        }
        if let Some(sh) = &self.p.shape {
            return shaped_taylor(&self.p, sh, y, c);
        }
        let pr = &self.p;
        let (kappa, beta) = (pr.kappa, pr.beta);
        c[0] = *y;
        if K == 1 {
            return true;
        }
        c[1] = [
            y[1],
            -kappa * y[1] - y[0] - pr.delta + y[2],
            beta * (pr.q - y[0] * y[2].sqrt()),
        ];
        if K == 2 {
            return true;
        }
        // s and its mirror image sr[K - 1 - i] = s[i]: every convolution term s[k - j] is then
        // sr[K - 1 - k + j], so each sum is a dot product of two forward runs (several
        // accumulators, no bounds checks inside), not a dependent chain of adds.
        let mut s = [0.0; K];
        let mut sr = [0.0; K];
        // The lift's coefficients, contiguous for the product.
        let mut x = [0.0; K];
        x[0] = y[0];
        s[0] = y[2].sqrt();
        sr[K - 1] = s[0];
        let h = 0.5 / s[0];
        x[1] = c[1][0];
        s[1] = c[1][2] * h;
        sr[K - 2] = s[1];
        // P_k = prod_k - x_0 s_k, the part of the product known before s_k.
        let mut p_prev = x[1] * s[0];
        let c1 = c[1];
        let half = inverse(1);
        c[2] = [
            c1[1] * half,
            (-kappa * c1[1] - c1[0] + c1[2]) * half,
            -beta * (p_prev + x[0] * s[1]) * half,
        ];
        x[2] = c[2][0];
        let two_h_s1 = 2.0 * h * s[1];
        for k in 2..K - 1 {
            let b = beta * inverse(k - 1);
            // cross_k = sum_{j=1}^{k-1} s_j s_{k-j}, folded in half, without its terms in
            // s_{k-1} (2 s_1 s_{k-1} for k >= 3, which goes into α).
            let mut cross = if k % 2 == 0 { s[k / 2] * s[k / 2] } else { 0.0 };
            let alpha = if k >= 3 {
                let m = (k - 1) / 2;
                if m >= 2 {
                    cross += 2.0 * dot(&s[2..=m], &sr[K + 1 - k..=K - 1 - k + m]);
                }
                -(h * b * x[0] + two_h_s1)
            } else {
                -h * b * x[0]
            };
            let gamma = -h * (b * p_prev + cross);
            let sk = alpha * s[k - 1] + gamma;
            s[k] = sk;
            sr[K - 1 - k] = sk;
            // prod_k = sum_{j=0}^{k} x_j s_{k-j}.
            let p = dot(&x[2..=k], &sr[K + 1 - k..K]) + x[1] * s[k - 1];
            p_prev = p;
            let inv = inverse(k);
            let ck = c[k];
            c[k + 1] = [
                ck[1] * inv,
                (-kappa * ck[1] - ck[0] + ck[2]) * inv,
                -beta * (p + x[0] * sk) * inv,
            ];
            x[k + 1] = c[k + 1][0];
        }
        true
    }
}

/// `1 / (k + 1)` for the series recursions: from [`INVERSE`] (no division per coefficient)
/// up to its length, computed beyond.
fn inverse(k: usize) -> f64 {
    INVERSE.get(k).copied().unwrap_or(1.0 / (k + 1) as f64)
}

/// The table of [`inverse`].
const INVERSE: [f64; 64] = {
    let mut t = [0.0; 64];
    let mut k = 0;
    while k < 64 {
        t[k] = 1.0 / (k + 1) as f64;
        k += 1;
    }
    t
};

/// `sum a[i] b[i]` over two runs of equal length, in four interleaved partial sums.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (p, q) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] += p[l] * q[l];
        }
    }
    let mut rest = 0.0;
    for (p, q) in ra.iter().zip(rb) {
        rest += p * q;
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + rest
}

/// The first root of `D(y) sqrt((y + δ) / A(y)) = q` on `(0, 1e6]`: bracketed by doubling
/// from the paper model's root, then the Illinois method. NaN where there is none (the area
/// vanishing first, or the flow never reaching `q`).
fn shaped_equilibrium_lift(sh: &LiftShape, q: f64, d: f64) -> f64 {
    let g = |y: f64| {
        let a = sh.area(y)[0];
        if a <= 0.0 {
            return f64::NAN;
        }
        sh.outflow(y)[0] * ((y + d) / a).sqrt() - q
    };
    // Scan upwards for the first sign change, from small lifts (several roots are possible).
    let mut lo = 0.0;
    let mut hi = (q / d.sqrt()).min(q.powf(2.0 / 3.0)) * 1e-3;
    let mut g_lo = -q;
    let mut g_hi = g(hi);
    while g_hi.is_nan() || g_hi < 0.0 {
        if g_hi.is_nan() || hi > 1e6 {
            return f64::NAN;
        }
        lo = hi;
        g_lo = g_hi;
        hi *= 1.5;
        g_hi = g(hi);
    }
    let mut side = 0;
    for _ in 0..200 {
        let x = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
        let gx = g(x);
        if gx == 0.0 || !gx.is_finite() {
            return x;
        }
        if gx < 0.0 {
            lo = x;
            g_lo = gx;
            if side == -1 {
                g_hi *= 0.5;
            }
            side = -1;
        } else {
            hi = x;
            g_hi = gx;
            if side == 1 {
                g_lo *= 0.5;
            }
            side = 1;
        }
        if hi - lo <= 4.0 * f64::EPSILON * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Taylor coefficients of the free flow with a lift-dependent area and discharge: series
/// arithmetic for `x²`, `x³`, `√y3`, `A(x) y3` and `D(x) √y3`, one order at a time.
fn shaped_taylor<const K: usize>(
    p: &ValveParams,
    sh: &LiftShape,
    y: &[f64; 3],
    c: &mut [[f64; 3]; K],
) -> bool {
    let [a1, a2] = sh.area;
    let [c1, c2] = sh.discharge;
    let mut x2 = [0.0; K];
    let mut x3 = [0.0; K];
    let mut s = [0.0; K];
    let mut area = [0.0; K];
    let mut out = [0.0; K];
    c[0] = *y;
    s[0] = y[2].sqrt();
    for k in 0..K - 1 {
        let x = |j: usize| c[j][0];
        x2[k] = (0..=k).map(|j| x(j) * x(k - j)).sum();
        x3[k] = (0..=k).map(|j| x2[j] * x(k - j)).sum();
        if k > 0 {
            let cross: f64 = (1..k).map(|j| s[j] * s[k - j]).sum();
            s[k] = (c[k][2] - cross) / (2.0 * s[0]);
        }
        area[k] = f64::from(u8::from(k == 0)) + a1 * x(k) + a2 * x2[k];
        out[k] = x(k) + c1 * x2[k] + c2 * x3[k];
        let force: f64 = (0..=k).map(|j| area[j] * c[k - j][2]).sum();
        let flow: f64 = (0..=k).map(|j| out[j] * s[k - j]).sum();
        let inv = inverse(k);
        let (forcing, inflow) = if k == 0 { (p.delta, p.q) } else { (0.0, 0.0) };
        let ck = c[k];
        c[k + 1] = [
            ck[1] * inv,
            (-p.kappa * ck[1] - ck[0] - forcing + force) * inv,
            p.beta * (inflow - flow) * inv,
        ];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::{integrate, StepperOptions};

    /// The Taylor series of a flight from the seat, summed at short times, against the
    /// integrator at a tight tolerance (an independent computation).
    #[test]
    fn taylor_series_agrees_with_the_integrator() {
        let v = Valve::new(ValveParams {
            q: 0.1,
            delta: 20.0,
            ..ValveParams::default()
        })
        .unwrap();
        let opts = StepperOptions {
            rtol: 1e-14,
            atol: 1e-15,
            ..StepperOptions::default()
        };
        for y0 in [[0.0, 0.2, 17.5], [0.0, 0.01, 19.8], [0.3, -0.4, 12.0]] {
            let mut c = [[0.0; 3]; 27];
            assert!(v.taylor(&y0, &mut c));
            for t in [0.01, 0.05, 0.1] {
                let (exact, _) =
                    integrate(&|y: &[f64; 3]| Some(v.rhs(y)), 0.0, y0, t, opts).unwrap();
                let mut sum = [0.0; 3];
                let mut tk = 1.0;
                for ck in &c {
                    for i in 0..3 {
                        sum[i] += ck[i] * tk;
                    }
                    tk *= t;
                }
                for i in 0..3 {
                    let scale = 1.0 + exact[i].abs();
                    assert!(
                        (sum[i] - exact[i]).abs() < 1e-13 * scale,
                        "y0 {y0:?} t {t} component {i}: series {} vs integrator {}",
                        sum[i],
                        exact[i]
                    );
                }
            }
        }
    }
}
