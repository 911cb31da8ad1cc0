//! The intervals a time series marks as bands: sticking (from a stick to its release) and
//! chatter (from the contact a sequence was summed from to its end), gathered from a run's
//! events as they stream, neighbours closer than a pixel of the time axis merged so that a
//! long run keeps a bounded list.

use poppet::sim::Event;

/// Pixels across the time axis the merge is fine enough for.
const RESOLUTION: f64 = 4000.0;

/// Sticking and chatter intervals of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Bands {
    /// Sticking intervals `(from, to)`.
    pub sticking: Vec<(f64, f64)>,
    /// Chatter sequences `(from, to)`.
    pub chatter: Vec<(f64, f64)>,
    origin: Option<f64>,
    stuck_since: Option<f64>,
}

impl Bands {
    /// Takes in one event of the run (others than stick, release and chatter are ignored
    /// but for the time axis's origin).
    pub fn observe<const N: usize>(&mut self, e: &Event<N>) {
        let t = e.time_state().0;
        self.origin.get_or_insert(t);
        match *e {
            Event::Stick { t, .. } => {
                self.stuck_since.get_or_insert(t);
            }
            Event::Release { t, .. } => {
                if let Some(t0) = self.stuck_since.take() {
                    self.add_sticking(t0, t);
                }
            }
            Event::Chatter { t_first, t_end, .. } => {
                let gap = self.gap(t_end);
                merge(&mut self.chatter, (t_first, t_end), gap);
            }
            _ => {}
        }
    }

    /// Closes a sticking phase still open at the run's end `t`.
    pub fn close(&mut self, t: f64) {
        if let Some(t0) = self.stuck_since.take() {
            self.add_sticking(t0, t);
        }
    }

    fn add_sticking(&mut self, t0: f64, t1: f64) {
        let gap = self.gap(t1);
        merge(&mut self.sticking, (t0, t1), gap);
    }

    /// A pixel of a time axis from the origin to `t` (the axis only grows: never coarser than
    /// the final one's).
    fn gap(&self, t: f64) -> f64 {
        (t - self.origin.unwrap_or(t)) / RESOLUTION
    }
}

fn merge(list: &mut Vec<(f64, f64)>, (t0, t1): (f64, f64), gap: f64) {
    match list.last_mut() {
        Some(last) if t0 - last.1 <= gap => last.1 = last.1.max(t1),
        _ => list.push((t0, t1)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stick(t: f64) -> Event<2> {
        Event::Stick {
            t,
            y: [0.0; 2],
            error: 0.0,
        }
    }

    fn release(t: f64) -> Event<2> {
        Event::Release { t, y: [0.0; 2] }
    }

    #[test]
    fn sticking_runs_from_stick_to_release_and_an_open_one_to_the_end() {
        let mut b = Bands::default();
        for e in [stick(1.0), release(2.0), stick(3.0)] {
            b.observe(&e);
        }
        b.close(4000.0);
        assert_eq!(b.sticking, vec![(1.0, 2.0), (3.0, 4000.0)]);
    }

    #[test]
    fn intervals_closer_than_a_pixel_merge() {
        let mut b = Bands::default();
        b.observe(&stick(0.0));
        b.observe(&release(1.0));
        // A pixel of the axis up to 4000 is 1: a gap of 0.5 merges, one of 10 does not.
        b.observe(&stick(1.5));
        b.observe(&release(4000.0));
        b.observe(&stick(4010.0));
        b.close(4020.0);
        assert_eq!(b.sticking, vec![(0.0, 4000.0), (4010.0, 4020.0)]);
    }
}
