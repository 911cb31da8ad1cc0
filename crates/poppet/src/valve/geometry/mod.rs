//! The geometry of chatter: pre-images of the grazing set (integrated backwards through
//! impacts) and the basin of complete chatter on the impact section.
//!
//! * [`reversed`]: the valve in reversed time, an impacting system of the same form whose impact
//!   law is the inverse one;
//! * [`preimages`]: the k-th pre-images of the grazing set `G = {y1 = 0, y2 = 0, y3 > δ}` on the
//!   impact section, with adaptive refinement of the parametrisation of `G`;
//! * [`basins`]: the fate of states just before an impact: complete chatter and sticking,
//!   incomplete chatter, or no chatter.

pub mod basins;
pub mod preimages;
pub mod reversed;
