//! The geometry of chatter: pre-images of the grazing set (integrated backwards through
//! impacts) and the basin of complete chatter on the impact section.
//!
//! * [`reversed`]: the valve's inverse impact law, which makes it
//!   [`Reversible`](crate::geometry::Reversible);
//! * [`preimages`]: the k-th pre-images of the grazing set `G = {y1 = 0, y2 = 0, y3 > δ}` on the
//!   impact section, the generic [`crate::geometry`] pre-images with `G` parametrised by `y3`;
//! * [`basins`]: the fate of states just before an impact: complete chatter and sticking,
//!   incomplete chatter, or no chatter.

pub mod basins;
pub mod preimages;
pub mod reversed;
