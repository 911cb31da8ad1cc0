//! Pre-images of the grazing set `G = {y1 = 0, y2 = 0, y3 > δ}` on the impact section.
//!
//! A point `g = (0, 0, y3)` of `G` is integrated backwards (the [`ReversedValve`]); its j-th
//! backward contact with the seat is a state just before a forward impact from which the orbit
//! reaches `g` after exactly `j` impacts (that impact counted). The parametrisation of `G` by
//! `y3` is refined where consecutive images lie far apart, and each curve is split into
//! branches where it stays broken.

use super::reversed::ReversedValve;
use crate::sim::{Event, Observer, SimOptions, Simulator};
use crate::valve::Valve;
use crate::Error;
use serde::Serialize;

/// The section on which pre-images are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Section {
    /// States just before an impact, `(0, y2 < 0, y3)`; that impact counts as the first.
    Impact,
    /// The plane `y2 = 0` with `y1 > 0` (the maxima of the lift in flight), `(y1, 0, y3)`.
    VelocityZero,
}

/// Settings of a pre-image computation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PreimageSettings {
    /// Highest pre-image order.
    pub k_max: usize,
    /// Upper end of the parametrisation of `G` (`y3` from just above δ to this).
    pub y3_max: f64,
    /// Initial number of points on `G`.
    pub samples: usize,
    /// Refine where consecutive images are further apart than this (in units of the image's
    /// extent in y2 and of δ in y3).
    pub gap: f64,
    /// Largest number of points on `G` in all.
    pub max_points: usize,
    /// Backward integration time allowed per point.
    pub t_max: f64,
    /// Integration tolerance.
    pub tol: f64,
    /// The section.
    pub section: Section,
}

impl PreimageSettings {
    /// Checks the settings for `valve`: an order from 1 to 12, `y3_max` above δ, 2 to
    /// `max_points` initial samples, `max_points` at most 10⁶.
    pub fn validate(&self, valve: &Valve) -> Result<(), Error> {
        let delta = valve.p.delta;
        if !(self.y3_max.is_finite() && self.y3_max > delta) {
            return Err(Error::setting("y3_max", self.y3_max, "must exceed δ"));
        }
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
        Ok(())
    }

    /// Defaults for a valve with precompression `delta`: `G` up to `y3 = 1.5 δ`.
    pub fn for_delta(delta: f64) -> Self {
        PreimageSettings {
            k_max: 5,
            y3_max: 1.5 * delta,
            samples: 200,
            gap: 0.01,
            max_points: 20_000,
            t_max: 200.0,
            tol: 1e-11,
            section: Section::Impact,
        }
    }
}

/// One point of a pre-image curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PreimagePoint {
    /// Number of impacts to reach `G` (this impact included).
    pub k: usize,
    /// Branch of the k-th curve (curves break where the backward orbits change their history).
    pub branch: usize,
    /// The point of `G` it reaches (its `y3`).
    pub g: f64,
    /// The point on the section: `(0, y2 < 0, y3)` just before the impact, or `(y1, 0, y3)`.
    pub y: [f64; 3],
}

struct Contacts {
    section: Section,
    contacts: usize,
    points: Vec<[f64; 3]>,
}

impl Observer<3> for Contacts {
    fn event(&mut self, e: &Event<3>) {
        match (self.section, e) {
            (_, Event::Impact { after, .. }) => {
                self.contacts += 1;
                if self.section == Section::Impact {
                    // The reversed state after the inverse law, read forwards: just before
                    // the impact.
                    self.points.push(ReversedValve::flip(after));
                }
            }
            // The first maximum of the lift after the j-th backward contact reaches G after
            // exactly j impacts.
            (Section::VelocityZero, Event::Maximum { y, .. })
                if self.points.len() + 1 == self.contacts =>
            {
                let mut p = ReversedValve::flip(y);
                p[1] = 0.0;
                self.points.push(p);
            }
            _ => {}
        }
    }
}

/// The backward images `1..=k_max` of the grazing point `(0, 0, g)`.
fn images(sim: &Simulator<'_, ReversedValve>, g: f64, s: &PreimageSettings) -> Vec<[f64; 3]> {
    let mut c = Contacts {
        section: s.section,
        contacts: 0,
        points: Vec::new(),
    };
    let _ = sim.run(0.0, [0.0, 0.0, g], s.t_max, &mut c);
    c.points.truncate(s.k_max);
    c.points
}

/// The pre-images of the grazing set of `valve`, orders `1..=k_max`.
pub fn preimages(valve: &Valve, s: &PreimageSettings) -> Result<Vec<PreimagePoint>, Error> {
    let delta = valve.p.delta;
    s.validate(valve)?;
    let rev = ReversedValve::new(*valve)?;
    let mut o = SimOptions::at_tolerance(s.tol);
    o.maxima = s.section == Section::VelocityZero;
    o.max_events = (8 * s.k_max + 16) as u64;
    o.chatter = crate::sim::ChatterMode::Resolve;
    o.velocity_floor = 0.0;
    let sim = Simulator::new(&rev, o)?;
    // Points of G from just above δ (the release point itself has no backward orbit).
    let lo = delta * (1.0 + 1e-6);
    let mut gs: Vec<f64> = (0..s.samples)
        .map(|i| lo + (s.y3_max - lo) * i as f64 / (s.samples - 1) as f64)
        .collect();
    let mut imgs: Vec<Vec<[f64; 3]>> = gs.iter().map(|g| images(&sim, *g, s)).collect();
    // The section's free coordinate: y2 on the impact section, y1 on y2 = 0.
    let c = if s.section == Section::Impact { 1 } else { 0 };
    let extent = |k: usize, imgs: &[Vec<[f64; 3]>]| {
        imgs.iter()
            .filter_map(|v| v.get(k))
            .fold(1e-12f64, |m, y| m.max(y[c].abs()))
    };
    let far = |a: &[f64; 3], b: &[f64; 3], e: f64| {
        ((a[c] - b[c]) / e).abs().max(((a[2] - b[2]) / delta).abs())
    };
    // Refinement: bisect intervals whose images are far apart, while the budget lasts.
    loop {
        let extents: Vec<f64> = (0..s.k_max).map(|k| extent(k, &imgs)).collect();
        let mut split = Vec::new();
        for i in 0..gs.len() - 1 {
            let needs = (0..s.k_max).any(|k| match (imgs[i].get(k), imgs[i + 1].get(k)) {
                (Some(a), Some(b)) => far(a, b, extents[k]) > s.gap,
                (None, None) => false,
                _ => true,
            });
            if needs && gs[i + 1] - gs[i] > 1e-12 * delta {
                split.push(i);
            }
        }
        if split.is_empty() || gs.len() + split.len() > s.max_points {
            break;
        }
        for &i in split.iter().rev() {
            let g = 0.5 * (gs[i] + gs[i + 1]);
            gs.insert(i + 1, g);
            imgs.insert(i + 1, images(&sim, g, s));
        }
    }
    // Curves with branches: a new branch where consecutive images stay far apart or vanish.
    let extents: Vec<f64> = (0..s.k_max).map(|k| extent(k, &imgs)).collect();
    let mut out = Vec::new();
    for k in 0..s.k_max {
        let mut branch = 0;
        let mut prev: Option<[f64; 3]> = None;
        for (g, im) in gs.iter().zip(&imgs) {
            match im.get(k) {
                Some(y) => {
                    if let Some(p) = prev {
                        if far(&p, y, extents[k]) > 4.0 * s.gap {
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
