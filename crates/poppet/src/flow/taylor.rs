//! A Taylor-series stepper for fields that supply their series (a model's
//! [`ImpactingSystem::taylor`]): the number of terms is fixed by the tolerance, each step's
//! length comes from the last two coefficients (Jorba & Zou, *Experimental Mathematics* 14,
//! 2005), and the step's own polynomial is its dense output.
//!
//! On the valve's impacting orbit at rtol 1e-8..1e-12 a step of 16 terms spans 1.5 to 2.3
//! DOP853 steps at the same cost or less, with end states as close to the exact flow
//! (`poppet bench --flights dop853|taylor`).

use super::field::{Field, FreeFlight};
use super::interpolant::Interpolant;
use super::stepper::{Step, StepperOptions};
use crate::model::ImpactingSystem;
use crate::Error;

/// A field with Taylor series of its flow: `c[k] = y^(k)(0) / k!` through `y`, `k < K`.
pub trait SeriesField<const N: usize>: Field<[f64; N]> {
    /// Fills `c` and returns `true`, or `false` where the series is not available.
    fn series<const K: usize>(&self, y: &[f64; N], c: &mut [[f64; N]; K]) -> bool;
}

impl<M: ImpactingSystem<N>, const N: usize> SeriesField<N> for FreeFlight<'_, M> {
    #[inline]
    fn series<const K: usize>(&self, y: &[f64; N], c: &mut [[f64; N]; K]) -> bool {
        self.0.taylor(y, c)
    }
}

/// Most terms a step uses.
pub const MAX_TERMS: usize = 28;
/// The step length is this share of the length at which the last two terms reach the
/// tolerance.
const SAFETY: f64 = 1.0;

/// Number of terms (order + 1) of a step: on the valve's impacting orbit (case a of `poppet
/// bench`) 16 terms were the fastest of 12, 16, 20 and 24 at rtol 1e-8, 1e-10 and 1e-12, with
/// end states as close to the exact flow as DOP853's (the step rule of the last two terms
/// lets higher orders overshoot at these tolerances).
pub const TERMS: usize = 16;

/// The polynomial of one Taylor step in the normalised time `theta` in [0, 1]: `p[k] = c[k]
/// h^k`.
#[derive(Debug, Clone, Copy)]
pub struct Polynomial<const N: usize> {
    /// Start of the step.
    pub t0: f64,
    /// Length of the step.
    pub h: f64,
    terms: usize,
    p: [[f64; N]; MAX_TERMS],
}

impl<const N: usize> Interpolant<[f64; N]> for Polynomial<N> {
    #[inline]
    fn t0(&self) -> f64 {
        self.t0
    }
    #[inline]
    fn h(&self) -> f64 {
        self.h
    }
    fn eval(&self, theta: f64) -> [f64; N] {
        let mut y = self.p[self.terms - 1];
        for k in (0..self.terms - 1).rev() {
            for i in 0..N {
                y[i] = y[i] * theta + self.p[k][i];
            }
        }
        y
    }
    #[inline]
    fn component(&self, i: usize, theta: f64) -> (f64, f64) {
        let (mut val, mut der) = (self.p[self.terms - 1][i], 0.0);
        for k in (0..self.terms - 1).rev() {
            der = der * theta + val;
            val = val * theta + self.p[k][i];
        }
        (val, der / self.h)
    }
}

/// The Taylor stepper with its coefficients and counters.
#[derive(Debug, Clone)]
pub struct Taylor<const N: usize> {
    /// Tolerances and limits.
    pub opts: StepperOptions,
    terms: usize,
    c: [[f64; N]; MAX_TERMS],
    /// Vector-field evaluations (one at the end of every step; the series are counted in
    /// `series`).
    pub nfev: u64,
    /// Series computed.
    pub series: u64,
    /// Accepted steps.
    pub accepted: u64,
    /// Halved trial steps (an end state outside the domain).
    pub rejected: u64,
}

impl<const N: usize> Taylor<N> {
    /// A stepper for the options, with [`TERMS`] terms per step.
    pub fn new(opts: StepperOptions) -> Self {
        Self::with_terms(opts, TERMS)
    }

    /// A stepper with `terms` terms per step (one of 12, 16, 20, 24, 28).
    pub fn with_terms(opts: StepperOptions, terms: usize) -> Self {
        let terms = terms.clamp(12, MAX_TERMS) / 4 * 4;
        Taylor {
            opts,
            terms,
            c: [[0.0; N]; MAX_TERMS],
            nfev: 0,
            series: 0,
            accepted: 0,
            rejected: 0,
        }
    }

    /// Number of terms per step.
    pub fn terms(&self) -> usize {
        self.terms
    }

    fn fill<F: SeriesField<N>>(&mut self, f: &F, y: &[f64; N]) -> bool {
        fn part<const N: usize, const K: usize>(
            c: &mut [[f64; N]; MAX_TERMS],
        ) -> &mut [[f64; N]; K] {
            (&mut c[..K]).try_into().expect("K <= MAX_TERMS")
        }
        self.series += 1;
        let c = &mut self.c;
        match self.terms {
            12 => f.series(y, part::<N, 12>(c)),
            16 => f.series(y, part::<N, 16>(c)),
            20 => f.series(y, part::<N, 20>(c)),
            24 => f.series(y, part::<N, 24>(c)),
            _ => f.series(y, part::<N, MAX_TERMS>(c)),
        }
    }

    /// Advances from `(t, y)` (with `fy = f(y)`) by one step of the length the series allows
    /// (not past `t_max`). `Ok(None)` when the field has no series at `y`.
    pub fn advance<F: SeriesField<N>>(
        &mut self,
        f: &F,
        t: f64,
        y: &[f64; N],
        fy: &[f64; N],
        t_max: f64,
    ) -> Result<Option<Step<[f64; N]>>, Error> {
        if !self.fill(f, y) {
            return Ok(None);
        }
        let k = self.terms;
        let (mut r1, mut r2) = (0.0f64, 0.0f64);
        for i in 0..N {
            let sc = self.opts.atol + self.opts.rtol * y[i].abs();
            r1 = r1.max(self.c[k - 1][i].abs() / sc);
            r2 = r2.max(self.c[k - 2][i].abs() / sc);
        }
        // min(r1^(-1/(k-1)), r2^(-1/(k-2))) as the exponential of the smaller logarithm: two
        // logarithms and one exponential instead of two powers (case a: `pow` took 7% of the
        // run's instructions, `ln` and `exp` take 4%).
        let log_reach = |r: f64, order: usize| {
            if r > 0.0 {
                -r.ln() / order as f64
            } else {
                f64::INFINITY
            }
        };
        let reach = log_reach(r1, k - 1).min(log_reach(r2, k - 2)).exp();
        let mut h = (SAFETY * reach).min(self.opts.max_step);
        if h.is_nan() || h <= 0.0 {
            return Err(Error::StepSizeUnderflow { t, h });
        }
        loop {
            let mut last = false;
            if t + h >= t_max {
                h = t_max - t;
                last = true;
            }
            if h < self.opts.min_step && !last {
                return Err(Error::StepSizeUnderflow { t, h });
            }
            let mut y1 = self.c[k - 1];
            for j in (0..k - 1).rev() {
                for i in 0..N {
                    y1[i] = y1[i] * h + self.c[j][i];
                }
            }
            self.nfev += 1;
            if let Some(f1) = f
                .eval(&y1)
                .filter(|f1| y1.iter().all(|v| v.is_finite()) && f1.iter().all(|v| v.is_finite()))
            {
                self.accepted += 1;
                return Ok(Some(Step {
                    t0: t,
                    h,
                    y0: *y,
                    f0: *fy,
                    y1,
                    f1,
                    h_next: h,
                }));
            }
            self.rejected += 1;
            h *= 0.5;
        }
    }

    /// A bound on the second time derivative of component `i` over the last step (of length
    /// `h`), from its coefficients: the bound of the step's [`Polynomial`] without building it.
    pub fn second_derivative_bound(&self, i: usize, h: f64) -> f64 {
        let (mut b, mut hk) = (0.0, 1.0);
        for k in 2..self.terms {
            b += (k * (k - 1)) as f64 * self.c[k][i].abs() * hk;
            hk *= h;
        }
        b
    }

    /// The polynomial of the step most recently taken by [`advance`](Self::advance).
    pub fn dense(&self, step: &Step<[f64; N]>) -> Polynomial<N> {
        let mut p = [[0.0; N]; MAX_TERMS];
        let mut hk = 1.0;
        for k in 0..self.terms {
            for i in 0..N {
                p[k][i] = self.c[k][i] * hk;
            }
            hk *= step.h;
        }
        Polynomial {
            t0: step.t0,
            h: step.h,
            terms: self.terms,
            p,
        }
    }
}
