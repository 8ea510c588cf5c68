//! [`Failure`]: why one of the commands `robot`, `ik`, `fk`, `jacobian`, `export`,
//! `workspace`, `validate` and `campaign` gave no result.
//!
//! A library error keeps its type as the [`std::error::Error::source`] of the failure (so that a
//! front-end can tell a kinematic failure from invalid data by downcasting along the chain);
//! [`Failure::Context`] adds what was being done (`loading robot file r.toml`), as the CLI's
//! messages say it.

/// Why a command gave no result.
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    /// An option is out of its range or options conflict (the CLI's usage error, exit 2).
    #[error("{0}")]
    Usage(String),
    /// The computation ran but has no answer: nothing reachable, every pose failed (exit 1).
    #[error("{0}")]
    NoAnswer(String),
    /// An input or option value is invalid (exit 2).
    #[error("{0}")]
    Invalid(String),
    /// A library error, as it is (its text, its type as the source).
    #[error("{0}")]
    Library(#[source] Box<dyn std::error::Error + Send + Sync + 'static>),
    /// `context` went wrong because of `source`.
    #[error("{context}")]
    Context {
        /// What was being done.
        context: String,
        /// Why it failed.
        #[source]
        source: Box<Failure>,
    },
}

impl Failure {
    /// A library error as a failure.
    pub fn library(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self::Library(Box::new(e))
    }

    /// The failure with what was being done in front.
    #[must_use]
    pub fn context(self, context: impl Into<String>) -> Self {
        Self::Context {
            context: context.into(),
            source: Box::new(self),
        }
    }

    /// Whether the failure (or the failure it wraps) is a [`Failure::NoAnswer`].
    pub fn is_no_answer(&self) -> bool {
        match self {
            Self::NoAnswer(_) => true,
            Self::Context { source, .. } => source.is_no_answer(),
            _ => false,
        }
    }

    /// Whether the failure (or the failure it wraps) is a [`Failure::Usage`].
    pub fn is_usage(&self) -> bool {
        match self {
            Self::Usage(_) => true,
            Self::Context { source, .. } => source.is_usage(),
            _ => false,
        }
    }
}

/// `.or_fail()` and `.or_fail_with(context)` on a library result.
pub trait OrFail<T> {
    /// The error as a [`Failure::Library`].
    ///
    /// # Errors
    /// The error, wrapped.
    fn or_fail(self) -> Result<T, Failure>;
    /// The error as a [`Failure::Library`] with `context` in front.
    ///
    /// # Errors
    /// The error, wrapped.
    fn or_fail_with<C: Into<String>>(self, context: impl FnOnce() -> C) -> Result<T, Failure>;
}

impl<T, E: std::error::Error + Send + Sync + 'static> OrFail<T> for Result<T, E> {
    fn or_fail(self) -> Result<T, Failure> {
        self.map_err(Failure::library)
    }

    fn or_fail_with<C: Into<String>>(self, context: impl FnOnce() -> C) -> Result<T, Failure> {
        self.map_err(|e| Failure::library(e).context(context()))
    }
}

/// Checks that `v` is finite and within `[lo, hi]`; the usage error names the option (as the
/// CLI spells it) and the bounds.
///
/// # Errors
/// [`Failure::Usage`] outside.
pub fn check_range(option: &str, v: f64, lo: f64, hi: f64) -> Result<f64, Failure> {
    if !(v.is_finite() && v >= lo && v <= hi) {
        return Err(Failure::Usage(format!(
            "{option} must be in [{}, {}] (got {})",
            num(lo),
            num(hi),
            num(v)
        )));
    }
    Ok(v)
}

/// A number as a user reads it at any magnitude: plain in [1e-4, 1e9), else `1e308` style.
pub fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e9).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Why `X,Y,Z` is not a vector.
#[derive(Debug, thiserror::Error)]
pub enum Vec3Error {
    /// Not three comma-separated parts.
    #[error("expected three comma-separated numbers, got `{0}`")]
    Count(String),
    /// A part is not a number.
    #[error("`{part}` in `{text}` is not a number")]
    NotANumber {
        /// The part.
        part: String,
        /// The whole text.
        text: String,
        /// The parser's error.
        #[source]
        source: std::num::ParseFloatError,
    },
    /// A part is not finite.
    #[error("`{part}` in `{text}` is not finite")]
    NotFinite {
        /// The part.
        part: String,
        /// The whole text.
        text: String,
    },
}

/// Parses `X,Y,Z` (parts trimmed, each finite) into a vector.
///
/// # Errors
/// [`Vec3Error`]: not three parts, a part not a number or not finite.
pub fn parse_vec3(s: &str) -> Result<crate::math::Vec3, Vec3Error> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(Vec3Error::Count(s.to_owned()));
    }
    let mut v = crate::math::Vec3::zeros();
    for (i, p) in parts.iter().enumerate() {
        let (part, text) = ((*p).to_owned(), s.to_owned());
        v[i] = p.parse::<f64>().map_err(|source| Vec3Error::NotANumber {
            part: part.clone(),
            text: text.clone(),
            source,
        })?;
        if !v[i].is_finite() {
            return Err(Vec3Error::NotFinite { part, text });
        }
    }
    Ok(v)
}

/// Whether the error `c` (one of a chain) says that the computation ran but has no answer
/// (exit 1): a kinematics or dynamics error, a simulation that stopped, [`Failure::NoAnswer`],
/// a calibration that is not identifiable or has no forward kinematics, a plan with no feasible
/// motion.
#[must_use]
pub fn is_no_answer(c: &(dyn std::error::Error + 'static)) -> bool {
    use crate::calibration::{CalibrationError as C, GeneralCalibrationError as G};
    use crate::simulation::SimulationError;
    let calibration = |e: &C| matches!(e, C::NotIdentifiable(_) | C::NoForwardKinematics { .. });
    c.downcast_ref::<crate::KinematicsError>().is_some()
        || c.downcast_ref::<crate::dynamics::DynamicsError>().is_some()
        || c.downcast_ref::<SimulationError>()
            .is_some_and(|s| !matches!(s, SimulationError::InvalidConfig { .. }))
        || c.downcast_ref::<Failure>()
            .is_some_and(|f| matches!(f, Failure::NoAnswer(_)))
        || c.downcast_ref::<C>().is_some_and(calibration)
        || c.downcast_ref::<crate::motion::PlanError>()
            .is_some_and(|e| {
                use crate::motion::PlanError as P;
                matches!(
                    e,
                    P::Kinematics { .. }
                        | P::Dynamics { .. }
                        | P::Infeasible { .. }
                        | P::NotConverged { .. }
                )
            })
        || c.downcast_ref::<G>().is_some_and(|e| match e {
            G::NotIdentifiable(_) => true,
            G::Calibration(e) => calibration(e),
            _ => false,
        })
        || c.downcast_ref::<crate::calibration::delta::DeltaError>()
            .is_some_and(|e| {
                use crate::calibration::delta::DeltaError as D;
                matches!(e, D::NoPoints { .. } | D::NoFit { .. } | D::Step { .. })
            })
}

/// The error and its causes on one line: `context: cause: cause`, a cause whose text the
/// message already contains left out (no "X: X"), multi-line parser messages (TOML) reduced to
/// their first line (which has the line and column) and the lines that say what is wrong, with
/// the source excerpt dropped; each part at most 300 characters.
#[must_use]
pub fn one_line(e: &(dyn std::error::Error + 'static)) -> String {
    let mut out = String::new();
    for cause in std::iter::successors(Some(e), |c| c.source()) {
        let text = cause.to_string();
        let mut parts: Vec<&str> = Vec::new();
        for (i, l) in text.lines().map(str::trim).enumerate() {
            // The excerpt of a TOML message: `  |`, `1 | a = [`, `  |    ^`.
            let excerpt = l.is_empty()
                || l.starts_with('|')
                || l.split_once('|')
                    .is_some_and(|(n, _)| n.trim().chars().all(|c| c.is_ascii_digit()));
            if i == 0 || !excerpt {
                parts.push(l);
            }
        }
        let mut text = readable_numbers(&parts.join("; "));
        if text.chars().count() > 300 {
            text = text.chars().take(300).collect::<String>() + "…";
        }
        if text.is_empty() || out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

/// `text` with every decimal number of more than 15 integer digits (`{:.6}` of 1e308 has 309)
/// written as `2.935052e306`.
#[must_use]
pub fn readable_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        out.push_str(&rest[..start]);
        let tail = &rest[start..];
        let int_len = tail
            .find(|c: char| !c.is_ascii_digit())
            .unwrap_or(tail.len());
        let mut end = int_len;
        if tail[end..].starts_with('.') {
            let frac = &tail[end + 1..];
            end += 1 + frac
                .find(|c: char| !c.is_ascii_digit())
                .unwrap_or(frac.len());
        }
        let number = &tail[..end];
        match number.parse::<f64>() {
            Ok(v) if int_len > 15 => out.push_str(&format!("{v:.6e}")),
            _ => out.push_str(number),
        }
        rest = &tail[end..];
    }
    out.push_str(rest);
    out
}
