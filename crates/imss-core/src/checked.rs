//! Checked configurations: one pattern for every crate's settings.
//!
//! A crate's settings come as a plain record of parameters, `…Params`, with public fields,
//! serde, defaults and (where it reads better) builder setters; nothing about it is trusted.
//! Its `check()` validates every field, naming the first bad one in the crate's error, and
//! returns the checked value, `…Config` = [`Checked<…Params>`]. A [`Checked`] value has a
//! private field: it is made only by a passing check (or by deserialisation, which runs the
//! same check), reads as its parameters through [`Deref`], and cannot be changed in place, so
//! a function that takes it needs no check of its own. This is linfa's
//! `…Params` → `check()` → `…ValidParams` pattern, with the checked type written once.
//!
//! # Example
//! ```
//! use imss_core::{Checked, Validate, check};
//!
//! /// How often to scan.
//! #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
//! struct ScanParams {
//!     /// Scans per second.
//!     rate: f64,
//! }
//! impl Validate for ScanParams {
//!     type Error = imss_core::Error;
//!     fn validate(&self) -> imss_core::Result<()> {
//!         check::positive("rate", self.rate)?;
//!         Ok(())
//!     }
//! }
//! type ScanConfig = Checked<ScanParams>;
//!
//! let cfg: ScanConfig = Checked::new(ScanParams { rate: 4.0 })?;
//! assert_eq!(cfg.rate, 4.0);
//! assert!(Checked::new(ScanParams { rate: 0.0 }).is_err());
//! // Deserialising a checked type checks it.
//! assert!(serde_json::from_str::<ScanConfig>(r#"{"rate": -1}"#).is_err());
//! # Ok::<(), imss_core::Error>(())
//! ```

use std::fmt;
use std::ops::Deref;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Parameters that can be checked.
pub trait Validate {
    /// The crate's error, naming the bad field.
    type Error: fmt::Display;

    /// Checks every field and their consistency.
    ///
    /// # Errors
    /// The first bad field, by name.
    fn validate(&self) -> Result<(), Self::Error>;
}

/// Parameters `P` that passed [`Validate::validate`].
///
/// Read it as `P` (through [`Deref`]); get the parameters back, to change and check again,
/// with [`Checked::into_params`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Checked<P>(P);

impl<P: Validate> Checked<P> {
    /// Checks `params`.
    ///
    /// # Errors
    /// What [`Validate::validate`] finds.
    pub fn new(params: P) -> Result<Self, P::Error> {
        params.validate()?;
        Ok(Self(params))
    }
}

impl<P> Checked<P> {
    /// The parameters, to change and check again.
    pub fn into_params(self) -> P {
        self.0
    }

    /// The parameters.
    pub fn params(&self) -> &P {
        &self.0
    }
}

impl<P> Deref for Checked<P> {
    type Target = P;
    fn deref(&self) -> &P {
        &self.0
    }
}

impl<P: Validate + Default> Default for Checked<P> {
    /// The checked default parameters.
    ///
    /// # Panics
    /// If `P`'s default fails its own check: a defect of the crate that defines `P`, which
    /// its tests rule out (never user input).
    fn default() -> Self {
        match Self::new(P::default()) {
            Ok(c) => c,
            Err(e) => panic!("the default {} fails its check: {e}", std::any::type_name::<P>()),
        }
    }
}

impl<P: Serialize> Serialize for Checked<P> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de, P: Validate + Deserialize<'de>> Deserialize<'de> for Checked<P> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Self::new(P::deserialize(d)?).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check;

    #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
    struct P {
        x: f64,
    }
    impl Validate for P {
        type Error = crate::Error;
        fn validate(&self) -> crate::Result<()> {
            check::non_negative("x", self.x)?;
            Ok(())
        }
    }

    #[test]
    fn checks_on_construction_and_deserialisation() {
        assert_eq!(Checked::new(P { x: 1.0 }).expect("valid").x, 1.0);
        assert!(Checked::new(P { x: -1.0 }).is_err());
        assert!(Checked::new(P { x: f64::NAN }).is_err());
        let c: Checked<P> = serde_json::from_str(r#"{"x": 2.0}"#).expect("valid");
        assert_eq!(serde_json::to_string(&c).expect("serialises"), r#"{"x":2.0}"#);
        let err = serde_json::from_str::<Checked<P>>(r#"{"x": -2.0}"#).expect_err("invalid");
        assert!(err.to_string().contains('x'), "{err}");
        assert_eq!(Checked::<P>::default().into_params(), P::default());
    }
}
