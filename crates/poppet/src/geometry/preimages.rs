//! Pre-images of the grazing set on the impact section, for any [`Reversible`] model.
//!
//! The grazing set `G` is where the orbit touches the seat with zero velocity and leaves it
//! (`y[POS] = y[VEL] = 0` with the free acceleration pushing away). A one-parameter piece of
//! it, `g ↦ γ(g)`, is given by the caller. Each point `γ(g)` is integrated backwards (the
//! [`Reversed`] model); its j-th backward contact with the seat is a state just before a
//! forward impact from which the orbit reaches `γ(g)` after exactly `j` impacts (that impact
//! counted). The parametrisation is refined where consecutive images lie far apart, and each
//! curve is split into branches where it stays broken.

use super::reversed::{flip, Reversed, Reversible};
use crate::sim::{ChatterMode, Event, Observer, SimOptions, Simulator};
use crate::Error;
use serde::Serialize;

/// The section on which pre-images are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Section {
    /// States just before an impact (`y[POS] = 0`, `y[VEL] < 0`); that impact counts as the
    /// first.
    Impact,
    /// States with `y[VEL] = 0` in flight (the maxima of the position).
    VelocityZero,
}

/// A one-parameter piece of the grazing set: `point(g)` for `g` in `(lo, hi)`.
pub struct GrazingSet<'a, const N: usize> {
    /// The grazing state at parameter `g` (position and velocity zero).
    pub point: &'a dyn Fn(f64) -> [f64; N],
    /// Lowest parameter value.
    pub lo: f64,
    /// Highest parameter value.
    pub hi: f64,
    /// Scale of each coordinate when deciding whether two images lie far apart; `None`
    /// scales a coordinate by the images' extent in it.
    pub scales: [Option<f64>; N],
}

/// How pre-images are computed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PreimageOptions {
    /// Highest pre-image order (1 to 12).
    pub k_max: usize,
    /// Initial number of points on the grazing set.
    pub samples: usize,
    /// Refine where consecutive images are further apart than this (in the coordinates'
    /// scales).
    pub gap: f64,
    /// Largest number of points on the grazing set in all (at most 10⁶).
    pub max_points: usize,
    /// Backward integration time allowed per point.
    pub t_max: f64,
    /// Integration tolerance.
    pub tol: f64,
    /// The section.
    pub section: Section,
}

impl PreimageOptions {
    /// Checks the options.
    pub fn validate(&self) -> Result<(), Error> {
        if self.k_max == 0 || self.k_max > 12 {
            return Err(Error::setting(
                "k_max",
                self.k_max as f64,
                "choose an order from 1 to 12",
            ));
        }
        if self.samples < 2 || self.samples > self.max_points {
            return Err(Error::setting(
                "samples",
                self.samples as f64,
                &format!(
                    "need 2 to {} initial points on the grazing set",
                    self.max_points
                ),
            ));
        }
        if self.gap.is_nan() || self.gap <= 0.0 {
            return Err(Error::setting("gap", self.gap, "must be > 0"));
        }
        if self.max_points > 1_000_000 {
            return Err(Error::setting(
                "max_points",
                self.max_points as f64,
                "at most 10^6 points on the grazing set",
            ));
        }
        if !(self.t_max.is_finite() && self.t_max > 0.0) {
            return Err(Error::setting(
                "t_max",
                self.t_max,
                "must be finite and > 0",
            ));
        }
        Ok(())
    }
}

/// One point of a pre-image curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PreimagePoint<const N: usize> {
    /// Number of impacts to reach the grazing set (this impact included).
    pub k: usize,
    /// Branch of the k-th curve (curves break where the backward orbits change their history).
    pub branch: usize,
    /// The parameter of the grazing point it reaches.
    pub g: f64,
    /// The point on the section (forward coordinates).
    #[serde(with = "state")]
    pub y: [f64; N],
}

/// Serialises a state of any dimension as a sequence.
mod state {
    use serde::Serializer;
    pub fn serialize<S: Serializer, const N: usize>(y: &[f64; N], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(y.iter())
    }
}

struct Contacts<const N: usize> {
    section: Section,
    /// The velocity coordinate.
    vel: usize,
    contacts: usize,
    points: Vec<[f64; N]>,
}

impl<const N: usize> Observer<N> for Contacts<N> {
    fn event(&mut self, e: &Event<N>) {
        let forward = |z: &[f64; N]| {
            let mut y = *z;
            y[self.vel] = -y[self.vel];
            y
        };
        match (self.section, e) {
            (_, Event::Impact { after, .. }) => {
                self.contacts += 1;
                if self.section == Section::Impact {
                    // The reversed state after the inverse law, read forwards: just before
                    // the impact.
                    let p = forward(after);
                    self.points.push(p);
                }
            }
            // The first maximum after the j-th backward contact reaches G after exactly j
            // impacts.
            (Section::VelocityZero, Event::Maximum { y, .. })
                if self.points.len() + 1 == self.contacts =>
            {
                let mut p = forward(y);
                p[self.vel] = 0.0;
                self.points.push(p);
            }
            _ => {}
        }
    }
}

/// The pre-images of orders `1..=k_max` of the piece `set` of the grazing set of `model`.
pub fn preimages<M: Reversible<N>, const N: usize>(
    model: &M,
    set: &GrazingSet<'_, N>,
    s: &PreimageOptions,
) -> Result<Vec<PreimagePoint<N>>, Error> {
    s.validate()?;
    if !(set.lo.is_finite() && set.hi.is_finite() && set.lo < set.hi) {
        return Err(Error::setting(
            "grazing set",
            set.lo,
            "needs a finite range low < high",
        ));
    }
    if set
        .scales
        .iter()
        .flatten()
        .any(|v| !(v.is_finite() && *v > 0.0))
    {
        return Err(Error::setting(
            "scales",
            f64::NAN,
            "coordinate scales must be finite and > 0",
        ));
    }
    let rev = Reversed::new(model.clone())?;
    let mut o = SimOptions::at_tolerance(s.tol);
    o.maxima = s.section == Section::VelocityZero;
    o.max_events = (8 * s.k_max + 16) as u64;
    o.chatter = ChatterMode::Resolve;
    o.velocity_floor = 0.0;
    let sim = Simulator::new(&rev, o)?;
    // The backward images 1..=k_max of the grazing point γ(g).
    let images = |g: f64| -> Vec<[f64; N]> {
        let mut c = Contacts {
            section: s.section,
            vel: M::VEL,
            contacts: 0,
            points: Vec::new(),
        };
        let mut z = flip::<M, N>(&(set.point)(g));
        z[M::POS] = 0.0;
        z[M::VEL] = 0.0;
        let _ = sim.run(0.0, z, s.t_max, &mut c);
        c.points.truncate(s.k_max);
        c.points
    };
    let span = set.lo.abs().max(set.hi.abs()).max(set.hi - set.lo);
    let mut gs: Vec<f64> = (0..s.samples)
        .map(|i| set.lo + (set.hi - set.lo) * i as f64 / (s.samples - 1) as f64)
        .collect();
    let mut imgs: Vec<Vec<[f64; N]>> = gs.iter().map(|g| images(*g)).collect();
    // The scale of each coordinate in the images of order k: fixed, or their extent.
    let scales = |imgs: &[Vec<[f64; N]>]| -> Vec<[f64; N]> {
        (0..s.k_max)
            .map(|k| {
                let mut sc = [0.0; N];
                for i in 0..N {
                    sc[i] = set.scales[i].unwrap_or_else(|| {
                        imgs.iter()
                            .filter_map(|v| v.get(k))
                            .fold(1e-12f64, |m, y| m.max(y[i].abs()))
                    });
                }
                sc
            })
            .collect()
    };
    let far = |a: &[f64; N], b: &[f64; N], sc: &[f64; N]| {
        (0..N).fold(0.0f64, |m, i| m.max(((a[i] - b[i]) / sc[i]).abs()))
    };
    // Refinement: bisect intervals whose images are far apart, while the budget lasts.
    loop {
        let sc = scales(&imgs);
        let mut split = Vec::new();
        for i in 0..gs.len() - 1 {
            let needs = (0..s.k_max).any(|k| match (imgs[i].get(k), imgs[i + 1].get(k)) {
                (Some(a), Some(b)) => far(a, b, &sc[k]) > s.gap,
                (None, None) => false,
                _ => true,
            });
            if needs && gs[i + 1] - gs[i] > 1e-12 * span {
                split.push(i);
            }
        }
        if split.is_empty() || gs.len() + split.len() > s.max_points {
            break;
        }
        for &i in split.iter().rev() {
            let g = 0.5 * (gs[i] + gs[i + 1]);
            gs.insert(i + 1, g);
            imgs.insert(i + 1, images(g));
        }
    }
    // Curves with branches: a new branch where consecutive images stay far apart or vanish.
    let sc = scales(&imgs);
    let mut out = Vec::new();
    for k in 0..s.k_max {
        let mut branch = 0;
        let mut prev: Option<[f64; N]> = None;
        for (g, im) in gs.iter().zip(&imgs) {
            match im.get(k) {
                Some(y) => {
                    if let Some(p) = prev {
                        if far(&p, y, &sc[k]) > 4.0 * s.gap {
                            branch += 1;
                        }
                    }
                    out.push(PreimagePoint {
                        k: k + 1,
                        branch,
                        g: *g,
                        y: *y,
                    });
                    prev = Some(*y);
                }
                None => {
                    if prev.is_some() {
                        branch += 1;
                    }
                    prev = None;
                }
            }
        }
    }
    Ok(out)
}
