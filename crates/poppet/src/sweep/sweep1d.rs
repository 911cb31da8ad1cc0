//! One-parameter brute-force sweeps: up, down (each value starts from the final state of the
//! previous one, so hysteresis shows) or fresh (every value from the same start).

use super::classify::{attractor, Attractor, WindowSettings};
use super::executor::{run_grid, GridJob};
use super::grid::Axis;
use crate::cont::Watch;
use crate::model::ImpactingSystem;
use crate::sim::SimOptions;
use crate::study::Deadline;
use crate::Error;
use serde::{Deserialize, Serialize};

/// Values of the parameter in a sweep unless told otherwise.
pub const DEFAULT_POINTS: usize = 100;

/// The integration tolerance of a sweep's runs unless told otherwise (brute force: looser
/// than the continuations' 10⁻¹⁰).
pub const DEFAULT_TOL: f64 = 1e-8;

/// Direction of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Direction {
    /// Increasing parameter, state carried.
    Up,
    /// Decreasing parameter, state carried.
    Down,
    /// Every value from the same start.
    Fresh,
}

impl Direction {
    /// `up`, `down` or `fresh`.
    pub fn name(&self) -> &'static str {
        match self {
            Direction::Up => "up",
            Direction::Down => "down",
            Direction::Fresh => "fresh",
        }
    }
}

/// One value of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepPoint {
    /// Parameter value.
    pub value: f64,
    /// Direction of the sweep it belongs to.
    pub direction: Direction,
    /// The attractor found.
    pub attractor: Attractor,
}

/// Sweeps `axis` (a parameter of `model`) in `direction` from `y0`, calling `each` as every
/// value finishes (in sweep order). A fresh sweep may run its values in any order (the callback
/// still sees them in axis order); a carried sweep is sequential.
pub fn sweep<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    axis: &Axis,
    direction: Direction,
    y0: [f64; N],
    opts: &SimOptions,
    window: &WindowSettings,
    each: &mut dyn FnMut(&SweepPoint),
) -> Result<(), Error> {
    sweep_watched(
        model,
        axis,
        direction,
        y0,
        opts,
        window,
        &Watch::default(),
        each,
    )
}

/// [`sweep`], checking `watch` before every value: once it has stopped, the sweep ends with
/// [`Error::Interrupted`] (the values before it delivered). A fresh sweep runs its values in
/// parallel.
#[allow(clippy::too_many_arguments)]
pub fn sweep_watched<M: ImpactingSystem<N>, const N: usize>(
    model: &M,
    axis: &Axis,
    direction: Direction,
    y0: [f64; N],
    opts: &SimOptions,
    window: &WindowSettings,
    watch: &Watch,
    each: &mut dyn FnMut(&SweepPoint),
) -> Result<(), Error> {
    model.param(&axis.name)?;
    let stopped = |value: f64| Error::Interrupted(format!("at {} = {value}", axis.name));
    if direction == Direction::Fresh {
        // Every value from the same start: independent cells, through the grid executor.
        let compute = |i: usize| -> Result<SweepPoint, Error> {
            let value = axis.value(i);
            let m = model.with_param(&axis.name, value)?;
            Ok(SweepPoint {
                value,
                direction,
                attractor: attractor(&m, y0, opts, window)?,
            })
        };
        let mut sink = |_: usize, p: Result<SweepPoint, Error>| -> Result<(), Error> {
            each(&p?);
            Ok(())
        };
        let done = run_grid(
            GridJob::all(axis.n),
            &compute,
            &mut sink,
            &Deadline(watch.clone()),
            "sweep",
        )?;
        if !done.complete() {
            return Err(stopped(axis.value(done.computed.min(axis.n - 1))));
        }
        return Ok(());
    }
    let order: Vec<usize> = match direction {
        Direction::Down => (0..axis.n).rev().collect(),
        _ => (0..axis.n).collect(),
    };
    let mut y = y0;
    for i in order {
        let value = axis.value(i);
        if watch.stopped() {
            return Err(stopped(value));
        }
        let m = model.with_param(&axis.name, value)?;
        let a = attractor(&m, y, opts, window)?;
        for (k, v) in a.y_end.iter().enumerate() {
            y[k] = *v;
        }
        if !m.in_domain(&y) {
            y = y0;
        }
        each(&SweepPoint {
            value,
            direction,
            attractor: a,
        });
    }
    Ok(())
}
