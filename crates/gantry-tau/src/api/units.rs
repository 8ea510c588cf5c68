//! `serde` helpers for the unit suffixes of `docs/json.md`: library values are SI (m, s, N,
//! rad); a key that says `_mm` or `_deg` is converted here, at serialisation, and nowhere else.
//!
//! Use them as `#[serde(rename = "mean_mm", serialize_with = "units::mm")]`.

use serde::Serializer;
use serde::ser::SerializeSeq;

use crate::math::Vec3;

/// Metres as millimetres.
///
/// # Errors
/// The serializer's.
pub fn mm<S: Serializer>(metres: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(metres * 1e3)
}

/// An optional length in m as mm (`None`: `null`).
///
/// # Errors
/// The serializer's.
pub fn opt_mm<S: Serializer>(metres: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match metres {
        Some(m) => s.serialize_f64(m * 1e3),
        None => s.serialize_none(),
    }
}

/// Lengths in m as mm, element-wise (`None`: `null`).
///
/// # Errors
/// The serializer's.
pub fn opt_mm_seq<S: Serializer>(metres: &[Option<f64>], s: S) -> Result<S::Ok, S::Error> {
    let mut seq = s.serialize_seq(Some(metres.len()))?;
    for m in metres {
        seq.serialize_element(&m.map(|m| m * 1e3))?;
    }
    seq.end()
}

/// Lengths in m as mm, element-wise.
///
/// # Errors
/// The serializer's.
pub fn mm_seq<S: Serializer>(metres: &[f64], s: S) -> Result<S::Ok, S::Error> {
    let mut seq = s.serialize_seq(Some(metres.len()))?;
    for m in metres {
        seq.serialize_element(&(m * 1e3))?;
    }
    seq.end()
}

/// Radians as degrees.
///
/// # Errors
/// The serializer's.
pub fn deg<S: Serializer>(radians: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(radians.to_degrees())
}

/// A 3-vector as `[x, y, z]` (its unit is the key's).
///
/// # Errors
/// The serializer's.
pub fn vec3<S: Serializer>(v: &Vec3, s: S) -> Result<S::Ok, S::Error> {
    let mut seq = s.serialize_seq(Some(3))?;
    for x in v.iter() {
        seq.serialize_element(x)?;
    }
    seq.end()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Sample {
        #[serde(rename = "a_mm", serialize_with = "mm")]
        a: f64,
        #[serde(rename = "b_mm", serialize_with = "opt_mm_seq")]
        b: Vec<Option<f64>>,
        #[serde(rename = "c_deg", serialize_with = "deg")]
        c: f64,
        #[serde(rename = "v_m", serialize_with = "vec3")]
        v: Vec3,
    }

    #[test]
    fn suffixes_convert_from_si() {
        let s = Sample {
            a: 0.0015,
            b: vec![Some(0.002), None],
            c: std::f64::consts::FRAC_PI_2,
            v: Vec3::new(1.0, 2.0, 3.0),
        };
        let json = serde_json::to_value(&s).unwrap();
        assert!((json["a_mm"].as_f64().unwrap() - 1.5).abs() < 1e-12);
        assert!((json["b_mm"][0].as_f64().unwrap() - 2.0).abs() < 1e-12);
        assert!(json["b_mm"][1].is_null());
        assert!((json["c_deg"].as_f64().unwrap() - 90.0).abs() < 1e-12);
        assert_eq!(json["v_m"], serde_json::json!([1.0, 2.0, 3.0]));
    }
}
