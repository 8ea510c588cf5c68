//! The checks of an instrument calibration's input: every sample's placement, plate and
//! numbers, every session's σ and lengths, the options.

use super::error::InstrumentError;
use super::fit::InstrumentOptions;
use super::session::InstrumentData;
use crate::calibration::data::MAX_COORDINATE;
use crate::calibration::per_chain::validate_lm;

/// Range of a ballbar's or a probe's σ, m.
pub const INSTRUMENT_SIGMA_RANGE: std::ops::RangeInclusive<f64> = 1e-9..=1e-2;
/// Range of a ballbar's length, m.
pub const BALLBAR_LENGTH_RANGE: std::ops::RangeInclusive<f64> = 1e-3..=10.0;
/// Largest |reading − length| of a ballbar, m.
pub const MAX_DEVIATION_M: f64 = 1.0;
/// Largest |offset| of a plate placement, m.
pub const MAX_OFFSET_M: f64 = 10.0;

/// Checks `data` and `options`.
///
/// # Errors
/// [`InstrumentError::Invalid`] naming the session field or the sample (0-based) and what is
/// wrong; [`InstrumentError::InvalidOption`]; the general options' errors as
/// [`InstrumentError::Tracker`].
pub(super) fn validate(
    data: &InstrumentData,
    options: &InstrumentOptions,
) -> Result<(), InstrumentError> {
    options
        .general
        .validate()
        .map_err(|e| InstrumentError::Tracker(Box::new(e.into())))?;
    validate_lm(&options.lm, "lm").map_err(|e| InstrumentError::InvalidOption {
        option: "lm",
        reason: e.to_string(),
    })?;
    if !(1e-12..=1.0).contains(&options.gauge_limit) {
        return Err(InstrumentError::InvalidOption {
            option: "gauge_limit",
            reason: "must be in [1e-12, 1] m".into(),
        });
    }
    let q_ok = |q: &crate::math::Vec3| q.iter().all(|v| v.is_finite() && v.abs() <= MAX_COORDINATE);
    if let Some(b) = &data.ballbar {
        let bad =
            |what: String, reason: &str| Err(InstrumentError::invalid("ballbar", what, reason));
        if !INSTRUMENT_SIGMA_RANGE.contains(&b.sigma_m) {
            return bad("sigma_m".into(), "must be in [1e-9, 1e-2] m");
        }
        if !BALLBAR_LENGTH_RANGE.contains(&b.length_m) {
            return bad("length_m".into(), "must be in [1e-3, 10] m");
        }
        if b.placements == 0 {
            return bad("placements".into(), "must be > 0");
        }
        for (i, s) in b.samples.iter().enumerate() {
            if s.placement >= b.placements {
                return bad(format!("sample {i}"), "placement beyond `placements`");
            }
            if !q_ok(&s.q) {
                return bad(format!("sample {i}"), "q is not finite within ±1e6 m");
            }
            if !(s.deviation_m.abs() <= MAX_DEVIATION_M) {
                return bad(
                    format!("sample {i}"),
                    "the deviation is not finite within ±1 m",
                );
            }
        }
        for p in 0..b.placements {
            if !b.samples.iter().any(|s| s.placement == p) {
                return bad(format!("placement {p}"), "has no samples");
            }
        }
    }
    if let Some(s) = &data.probe {
        let bad = |what: String, reason: &str| Err(InstrumentError::invalid("probe", what, reason));
        if !INSTRUMENT_SIGMA_RANGE.contains(&s.sigma_m) {
            return bad("sigma_m".into(), "must be in [1e-9, 1e-2] m");
        }
        if s.plates.is_empty() {
            return bad("plates".into(), "must not be empty");
        }
        for (j, pl) in s.plates.iter().enumerate() {
            if pl.offsets_m.is_empty() {
                return bad(format!("plate {j}"), "has no placements");
            }
            if pl.offsets_m.iter().any(|h| h.is_some()) && !pl.offsets_known() {
                return bad(
                    format!("plate {j}"),
                    "gives the offsets of some placements only: give all or none",
                );
            }
            if pl
                .offsets_m
                .iter()
                .flatten()
                .any(|h| !(h.abs() <= MAX_OFFSET_M))
            {
                return bad(format!("plate {j}"), "an offset is not finite within ±10 m");
            }
        }
        for (i, c) in s.contacts.iter().enumerate() {
            if c.plate >= s.plates.len() {
                return bad(format!("contact {i}"), "plate beyond `plates`");
            }
            if c.placement >= s.plates[c.plate].offsets_m.len() {
                return bad(
                    format!("contact {i}"),
                    "placement beyond its plate's placements",
                );
            }
            if !q_ok(&c.q) {
                return bad(format!("contact {i}"), "q is not finite within ±1e6 m");
            }
        }
    }
    if data.tracker.is_empty() && data.ballbar.is_none() && data.probe.is_none() {
        return Err(InstrumentError::invalid(
            "tracker",
            "data",
            "no measurements: give tracker poses, a ballbar or a probe session",
        ));
    }
    Ok(())
}
