//! [`SimulateError`]: why `gantry-tau simulate` has no run.

/// Why a simulation request has no run. The text names the CLI's options; a failed step keeps
/// the library's error as its [`std::error::Error::source`], so that a front-end can tell a
/// diverged or untrackable run ([`crate::simulation::SimulationError`]) from a bad input.
#[derive(Debug)]
pub enum SimulateError {
    /// An option out of its range (the CLI's usage errors, exit 2).
    Usage(String),
    /// An invalid option or input, or options that do not go together.
    Invalid(String),
    /// A step failed: `context` says which (e.g. `simulation`, or the source's own text),
    /// `source` why.
    Failed {
        /// What was being done.
        context: String,
        /// The library's error.
        source: Box<dyn std::error::Error + Send + Sync + 'static>,
    },
}

impl SimulateError {
    /// A closure that wraps an error with `context`, for `map_err`.
    pub fn context<E: std::error::Error + Send + Sync + 'static>(
        context: impl Into<String>,
    ) -> impl FnOnce(E) -> Self {
        let context = context.into();
        move |e| Self::Failed {
            context,
            source: Box::new(e),
        }
    }

    /// An error without context of its own: its text is the source's.
    pub fn wrap<E: std::error::Error + Send + Sync + 'static>(e: E) -> Self {
        Self::Failed {
            context: e.to_string(),
            source: Box::new(e),
        }
    }

    /// The library error at the end of the chain of sources of type `E`, if any.
    #[must_use]
    pub fn find<E: std::error::Error + 'static>(&self) -> Option<&E> {
        let mut cur: Option<&(dyn std::error::Error + 'static)> = std::error::Error::source(self);
        while let Some(e) = cur {
            if let Some(found) = e.downcast_ref::<E>() {
                return Some(found);
            }
            cur = e.source();
        }
        None
    }

    /// The text of the error and its sources on one line, `context: cause: cause`, a cause
    /// whose text is already there left out.
    #[must_use]
    pub fn chain_text(&self) -> String {
        let mut out = self.to_string();
        let mut cur = std::error::Error::source(self);
        while let Some(e) = cur {
            let text = e.to_string();
            if !out.contains(&text) {
                out.push_str(": ");
                out.push_str(&text);
            }
            cur = e.source();
        }
        out
    }
}

impl std::fmt::Display for SimulateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Usage(m) | Self::Invalid(m) => f.write_str(m),
            Self::Failed { context, .. } => f.write_str(context),
        }
    }
}

impl std::error::Error for SimulateError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Failed { source, .. } => Some(source.as_ref()),
            _ => None,
        }
    }
}
