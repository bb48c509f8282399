//! Checks on authored values, with errors that name the field path (`brushes[3].shape.radius`).
//!
//! Every scene type validates itself through [`Validate`], pushing field names onto a [`FieldPath`]
//! as it descends, so an error can say exactly which value is wrong.

use glam::Vec3;

/// Largest size of any authored number that loading accepts (positions, radii, rates,
/// directions): a million scene units. Beyond it, bounds, Lipschitz bounds and step lengths
/// lose all precision in f32 and a render would fail later without naming the field.
pub const MAX_MAGNITUDE: f32 = 1e6;

/// A value in a scene that is not allowed, with the path of the field that holds it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct ValidationError {
    /// Field path from the scene root, e.g. `brushes[3].shape.radius`.
    pub path: String,
    /// What is wrong with the value, in words a person can act on.
    pub message: String,
}

/// A path of field names and indices from the scene root down to one value.
#[derive(Debug, Clone, Default)]
pub struct FieldPath(String);

impl FieldPath {
    /// The root path (empty).
    pub fn root() -> Self {
        Self::default()
    }

    /// The path of field `name` below this one.
    pub fn field(&self, name: &str) -> Self {
        if self.0.is_empty() {
            Self(name.to_owned())
        } else {
            Self(format!("{}.{name}", self.0))
        }
    }

    /// The path of element `index` of the list at this path.
    pub fn index(&self, index: usize) -> Self {
        Self(format!("{}[{index}]", self.0))
    }

    /// An error at this path.
    pub fn error(&self, message: impl Into<String>) -> ValidationError {
        ValidationError {
            path: self.0.clone(),
            message: message.into(),
        }
    }

    /// Checks that `value` is finite and at most [`MAX_MAGNITUDE`] in size.
    pub fn finite(&self, value: f32) -> Result<(), ValidationError> {
        if !value.is_finite() {
            return Err(self.error(format!("must be a finite number, found {value}")));
        }
        if value.abs() > MAX_MAGNITUDE {
            return Err(self.error(format!(
                "must be at most {MAX_MAGNITUDE:e} in size, found {value:e}: scenes are \
                 authored near unit scale, and f32 arithmetic breaks down far from it"
            )));
        }
        Ok(())
    }

    /// Checks that `value` is finite and strictly positive.
    pub fn positive(&self, value: f32) -> Result<(), ValidationError> {
        self.finite(value)?;
        if value > 0.0 {
            Ok(())
        } else {
            Err(self.error(format!("must be greater than 0, found {value}")))
        }
    }

    /// Checks that `value` is finite and not negative.
    pub fn non_negative(&self, value: f32) -> Result<(), ValidationError> {
        self.finite(value)?;
        if value >= 0.0 {
            Ok(())
        } else {
            Err(self.error(format!("must not be negative, found {value}")))
        }
    }

    /// Checks that every component of `value` is finite and at most [`MAX_MAGNITUDE`] in size.
    pub fn finite_vec(&self, value: Vec3) -> Result<(), ValidationError> {
        if !value.is_finite() {
            return Err(self.error(format!("must have finite components, found {value}")));
        }
        if value.abs().max_element() > MAX_MAGNITUDE {
            return Err(self.error(format!(
                "every component must be at most {MAX_MAGNITUDE:e} in size, found {value}: \
                 scenes are authored near unit scale, and f32 arithmetic breaks down far from it"
            )));
        }
        Ok(())
    }

    /// Checks that every component of `value` is finite and strictly positive.
    pub fn positive_vec(&self, value: Vec3) -> Result<(), ValidationError> {
        self.finite_vec(value)?;
        if value.min_element() > 0.0 {
            Ok(())
        } else {
            Err(self.error(format!(
                "every component must be greater than 0, found {value}"
            )))
        }
    }

    /// Checks that `value` is finite and not (nearly) zero length; used for axes and directions.
    pub fn nonzero_vec(&self, value: Vec3) -> Result<(), ValidationError> {
        self.finite_vec(value)?;
        if value.length() > 1e-6 {
            Ok(())
        } else {
            Err(self.error(format!("must not be zero length, found {value}")))
        }
    }
}

impl std::fmt::Display for FieldPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Types whose authored values can be checked.
pub trait Validate {
    /// Returns the first value that is not allowed, naming its field path below `path`.
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError>;
}
