//! Helpers shared by integration tests: independent computations the tests compare with.

use poppet::flow::{Dop853, Field, Step, StepperOptions, Vector};
use poppet::sim::contact::bracketed_root;

/// One DOP853 step of `f` from `y` over exactly `h` (default options), taken as it is with
/// no error control: the step, its stepper (for the dense output) and the error norm.
#[allow(dead_code)]
pub fn one_step<V: Vector, F: Field<V>>(f: &F, y: V, h: f64) -> (Step<V>, Dop853<V>, f64) {
    let mut st = Dop853::new(StepperOptions::default());
    let fy = f.eval(&y).expect("a start inside the field's domain");
    let (y1, f1, err) = st.attempt(f, &y, &fy, h).expect("a step inside the domain");
    let step = Step {
        t0: 0.0,
        h,
        y0: y,
        f0: fy,
        y1,
        f1,
        h_next: h,
    };
    (step, st, err)
}

/// The local minima of the position `y[0]` on the free flight of `f` from the post-impact
/// state `y` (velocity `y[1]`), up to the first crossing of the seat or time `t_max`: the
/// state at each, located on the dense output. Integrated directly by DOP853 at 10⁻¹², with
/// no event logic of the simulator's.
#[allow(dead_code)]
pub fn flight_minima<const N: usize>(
    f: impl Fn(&[f64; N]) -> [f64; N],
    y: [f64; N],
    t_max: f64,
) -> Vec<[f64; N]> {
    let g = |z: &[f64; N]| Some(f(z));
    let opts = StepperOptions {
        rtol: 1e-12,
        atol: 1e-12,
        max_step: 0.01,
        ..StepperOptions::default()
    };
    let mut st: Dop853<[f64; N]> = Dop853::new(opts);
    let (mut t, mut z, mut fz, mut h) = (0.0, y, f(&y), 1e-4);
    let mut out = Vec::new();
    while t < t_max {
        let s = st.advance(&g, t, &z, &fz, h, t_max).unwrap();
        if s.y1[0] < -1e-9 {
            break; // a real contact with the seat
        }
        if s.y0[1] < 0.0 && s.y1[1] >= 0.0 {
            let d = st.dense(&g, &s).unwrap();
            let th = bracketed_root(0.0, 1.0, |th| {
                let (val, der) = d.component(1, th);
                (val, der * d.h)
            });
            out.push(d.eval(th));
        }
        (t, z, fz, h) = (s.t1(), s.y1, s.f1, s.h_next);
    }
    out
}

/// The impact law of a test model with state (position, velocity, q) on the seat, where an
/// impact reverses the velocity with restitution `r` and leaves q alone.
#[allow(dead_code)]
pub fn seat_impact(r: f64, y: &[f64; 3]) -> [f64; 3] {
    [0.0, -r * y[1], y[2]]
}

/// The Jacobian of [`seat_impact`].
#[allow(dead_code)]
pub fn seat_impact_jacobian(r: f64) -> [[f64; 3]; 3] {
    [[1.0, 0.0, 0.0], [0.0, -r, 0.0], [0.0, 0.0, 1.0]]
}

/// `Parameters` for a test model that has none: every name is refused.
#[allow(unused_macros)]
macro_rules! no_parameters {
    ($model:ty) => {
        impl poppet::model::Parameters for $model {
            fn param_names(&self) -> &'static [&'static str] {
                &[]
            }
            fn param(&self, name: &str) -> Result<f64, poppet::Error> {
                Err(poppet::Error::InvalidState(name.into()))
            }
            fn with_param(&self, name: &str, _value: f64) -> Result<Self, poppet::Error> {
                Err(poppet::Error::InvalidState(name.into()))
            }
        }
    };
}

/// How far one step of a section map returns `y` from itself (max norm), and ‖DP − I‖
/// (max row sum) of its Jacobian: a point that Newton's method accepted once its step was
/// below `tol` (relative to 1 + |x|) returns within (‖DP − I‖ + 1) · tol · (1 + |y|).
#[allow(dead_code)]
pub fn return_gap<const N: usize>(step: &poppet::orbits::MapStep<N>, y: &[f64; N]) -> (f64, f64) {
    let gap = (0..N)
        .map(|i| (step.next[i] - y[i]).abs())
        .fold(0.0, f64::max);
    let norm = (0..N)
        .map(|r| {
            (0..N)
                .map(|c| (step.jacobian[(r, c)] - f64::from(u8::from(r == c))).abs())
                .sum::<f64>()
        })
        .fold(0.0, f64::max);
    (gap, norm)
}
