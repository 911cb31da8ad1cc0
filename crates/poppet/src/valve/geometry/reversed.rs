//! The relief valve run backwards: its inverse impact law `y2⁺ → y2⁻ = −y2⁺ / r` makes it
//! [`Reversible`], so the generic chatter geometry applies (plastic impacts, `r = 0`,
//! cannot be reversed).

use crate::geometry::Reversible;
use crate::valve::Valve;
use crate::Error;

impl Reversible<3> for Valve {
    fn inverse_impact(&self, after: &[f64; 3]) -> [f64; 3] {
        [0.0, -after[1] / self.p.r, after[2]]
    }

    fn check_reversible(&self) -> Result<(), Error> {
        if self.p.r <= 0.0 {
            return Err(Error::parameter(
                "r",
                self.p.r,
                "impacts with r = 0 cannot be reversed",
            ));
        }
        Ok(())
    }
}
