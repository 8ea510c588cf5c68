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
