//! Named, validated parameters: every analysis can vary a model parameter by its name.

use crate::Error;

/// Access to a model's parameters by name. Setting a value validates it, so a model can
/// never hold an invalid parameter set.
pub trait Parameters: Sized + Clone {
    /// The parameter names, in a fixed order.
    fn param_names(&self) -> &'static [&'static str];

    /// The value of a named parameter.
    fn param(&self, name: &str) -> Result<f64, Error>;

    /// A copy of the model with one parameter changed (validated).
    fn with_param(&self, name: &str, value: f64) -> Result<Self, Error>;

    /// All parameters as (name, value) pairs, in the order of [`param_names`](Self::param_names).
    fn param_list(&self) -> Vec<(&'static str, f64)> {
        self.param_names()
            .iter()
            .filter_map(|n| self.param(n).ok().map(|v| (*n, v)))
            .collect()
    }
}

/// The error for a name that is not a parameter of the model.
pub fn unknown(name: &str, known: &[&str]) -> Error {
    Error::UnknownParameter {
        name: name.to_string(),
        known: known.join(", "),
    }
}

/// Checks that a value is finite.
pub fn finite(name: &str, value: f64) -> Result<f64, Error> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::parameter(name, value, "must be finite"))
    }
}
