//! The geometry of chatter on any impacting model that can be run backwards in time:
//!
//! * [`reversed`]: the [`Reversible`] trait (a model's inverse impact law) and [`Reversed`],
//!   the model in reversed time, itself an impacting system the simulator runs unchanged;
//! * [`forced`]: forced oscillators run backwards, their forcing circle kept attracting;
//! * [`preimages`](mod@preimages): the pre-images of a one-parameter piece of the grazing set, integrated
//!   backwards through impacts, with adaptive refinement of its parametrisation.
//!
//! The relief valve's basins of chatter, which rest on its pressure argument, are in its own
//! wing.

pub mod forced;
pub mod preimages;
pub mod reversed;

pub use preimages::{preimages, GrazingSet, PreimageOptions, PreimagePoint, Section};
pub use reversed::{Reversed, Reversible};
