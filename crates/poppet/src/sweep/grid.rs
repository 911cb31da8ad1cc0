//! Parameter grids: axes `A:B:N` (N evenly spaced values from A to B), the points of a
//! two-parameter grid in a fixed order (index = i_first * n_second + i_second), and
//! deterministic shards `i/n` (the points whose index is `i` modulo `n`).

use crate::Error;
use serde::{Deserialize, Serialize};

/// The most values an axis may have.
pub const MAX_AXIS: usize = 100_000;
/// The most points a two-parameter grid may have (a 3162 × 3162 map).
pub const MAX_GRID: usize = 10_000_000;

/// One axis of a grid: a named parameter and its values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// Parameter name.
    pub name: String,
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values (>= 1).
    pub n: usize,
}

impl Axis {
    /// Parses `A:B:N` for parameter `name`.
    pub fn parse(name: &str, spec: &str) -> Result<Axis, Error> {
        let bad = |why: &str| {
            Error::setting(name, f64::NAN, &format!("'{spec}': {why} (expected A:B:N)"))
        };
        let parts: Vec<&str> = spec.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("three fields needed"));
        }
        let from: f64 = parts[0]
            .trim()
            .parse()
            .map_err(|_| bad("A is not a number"))?;
        let to: f64 = parts[1]
            .trim()
            .parse()
            .map_err(|_| bad("B is not a number"))?;
        let n: usize = parts[2]
            .trim()
            .parse()
            .map_err(|_| bad("N is not a positive integer"))?;
        Axis::new(name, from, to, n)
    }

    /// A validated axis: finite ends, 1 ≤ N ≤ [`MAX_AXIS`], distinct ends for N > 1.
    pub fn new(name: &str, from: f64, to: f64, n: usize) -> Result<Axis, Error> {
        let axis =
            |what: &str, v: f64, why: &str| Error::setting(&format!("{name} axis {what}"), v, why);
        if !from.is_finite() {
            return Err(axis("start", from, "must be finite"));
        }
        if !to.is_finite() {
            return Err(axis("end", to, "must be finite"));
        }
        if n == 0 {
            return Err(axis("N", 0.0, "an axis needs N >= 1 values"));
        }
        if n > MAX_AXIS {
            return Err(axis(
                "N",
                n as f64,
                &format!("an axis has at most {MAX_AXIS} values"),
            ));
        }
        if n > 1 && from == to {
            return Err(axis(
                "end",
                to,
                &format!("equals the start: N = {n} values need distinct ends"),
            ));
        }
        // Values must be distinct in floating point too.
        if n > 1
            && ((to - from) / (n - 1) as f64).abs() <= 4.0 * f64::EPSILON * from.abs().max(to.abs())
        {
            return Err(axis(
                "N",
                n as f64,
                "too many values for the span: consecutive values would coincide",
            ));
        }
        Ok(Axis {
            name: name.to_string(),
            from,
            to,
            n,
        })
    }

    /// The `i`-th value.
    pub fn value(&self, i: usize) -> f64 {
        if self.n == 1 {
            self.from
        } else {
            self.from + (self.to - self.from) * i as f64 / (self.n - 1) as f64
        }
    }
}

/// A two-parameter grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// First axis (slow index).
    pub first: Axis,
    /// Second axis (fast index).
    pub second: Axis,
}

impl Grid {
    /// A validated grid of at most [`MAX_GRID`] points.
    pub fn new(first: Axis, second: Axis) -> Result<Grid, Error> {
        let len = first.n.saturating_mul(second.n);
        if len > MAX_GRID {
            return Err(Error::setting(
                "grid points",
                len as f64,
                &format!(
                    "{} × {} exceeds the largest grid, {MAX_GRID} points",
                    first.n, second.n
                ),
            ));
        }
        Ok(Grid { first, second })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.first.n * self.second.n
    }

    /// Whether the grid is empty (never, for validated axes).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The parameter values of point `index`.
    pub fn point(&self, index: usize) -> (f64, f64) {
        let (i, j) = (index / self.second.n, index % self.second.n);
        (self.first.value(i), self.second.value(j))
    }
}

/// A deterministic slice of a grid: the points with `index % count == part`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `0 <= part < count`.
    pub part: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole grid.
    pub const ALL: Shard = Shard { part: 0, count: 1 };

    /// Parses `i/n`.
    pub fn parse(spec: &str) -> Result<Shard, Error> {
        let bad = || {
            Error::setting(
                "shard",
                f64::NAN,
                &format!("'{spec}': expected i/n with 0 <= i < n"),
            )
        };
        let (a, b) = spec.split_once('/').ok_or_else(bad)?;
        let part: usize = a.trim().parse().map_err(|_| bad())?;
        let count: usize = b.trim().parse().map_err(|_| bad())?;
        if count == 0 || part >= count {
            return Err(bad());
        }
        Ok(Shard { part, count })
    }

    /// Whether point `index` belongs to this shard.
    pub fn contains(&self, index: usize) -> bool {
        index % self.count == self.part
    }
}
