//! JSON has no NaN: serde_json writes a NaN as `null`. These read `null` back as NaN,
//! for the record's numbers (`#[serde(deserialize_with = "...")]`).

use serde::{Deserialize, Deserializer};

/// NaN: the default of a number absent from an older record.
pub fn nan() -> f64 {
    f64::NAN
}

/// A number written by serde_json, `null` standing for NaN.
pub fn num<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// An array of numbers, `null` standing for NaN.
pub fn nums<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error>
where
    [Option<f64>; N]: Deserialize<'de>,
{
    Ok(<[Option<f64>; N]>::deserialize(d)?.map(|x| x.unwrap_or(f64::NAN)))
}

/// An array of arrays of numbers, `null` standing for NaN.
pub fn nums2<'de, D: Deserializer<'de>, const M: usize, const N: usize>(d: D) -> Result<[[f64; M]; N], D::Error>
where
    [[Option<f64>; M]; N]: Deserialize<'de>,
{
    Ok(<[[Option<f64>; M]; N]>::deserialize(d)?.map(|r| r.map(|x| x.unwrap_or(f64::NAN))))
}
