//! `#[serde(with = "crate::serde_nan")]` for an `f64` that may be NaN (a mean over no rows):
//! JSON has no NaN, so it is written as `null` and `null` is read back as NaN.

use serde::{Deserialize, Deserializer, Serializer};

/// NaN as `null`, any other value as itself.
pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    if x.is_nan() {
        s.serialize_none()
    } else {
        s.serialize_f64(*x)
    }
}

/// `null` as NaN.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}
