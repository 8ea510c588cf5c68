//! Why a design cannot be made ([`DesignError`]).

use crate::calibration::general_jacobian::JacobianError;
use thiserror::Error;

/// Why no design could be made.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DesignError {
    /// The Jacobian does not hold whole poses, has no columns, or has a non-finite entry (or
    /// one so large that $J^TJ$ overflows).
    #[error(
        "the identification Jacobian ({rows} rows) is not {rows_per_pose} finite rows per pose \
         with at least one column (and a finite J^TJ)"
    )]
    InvalidJacobian {
        /// Rows of the Jacobian.
        rows: usize,
        /// Rows per pose.
        rows_per_pose: usize,
    },
    /// More poses asked for than there are candidates.
    #[error("{requested} poses requested from {candidates} candidates")]
    TooFewCandidates {
        /// Poses requested.
        requested: usize,
        /// Candidates given.
        candidates: usize,
    },
    /// The requested poses measure fewer coordinates than there are identifiable combinations.
    #[error(
        "{requested} poses give {equations} equations, fewer than the {rank} identifiable \
         combinations: ask for at least {minimum}"
    )]
    TooFewPoses {
        /// Poses requested.
        requested: usize,
        /// Equations they give.
        equations: usize,
        /// Identifiable combinations.
        rank: usize,
        /// The fewest poses that could identify them.
        minimum: usize,
    },
    /// The candidates identify nothing.
    #[error("the candidate poses identify no parameter combination")]
    NothingIdentifiable,
    /// The Jacobian of a candidate could not be evaluated.
    #[error(transparent)]
    Jacobian(#[from] JacobianError),
    /// An option is outside its range.
    #[error("option `{option}` {reason}")]
    InvalidOption {
        /// The option (`rank_tolerance`, `ridge`, `priors.length_m`, …).
        option: &'static str,
        /// Its range and the value given.
        reason: String,
    },
    /// The subspace basis does not fit the Jacobian: it must have as many rows as the Jacobian
    /// has columns, at least one column, and finite entries.
    #[error(
        "the subspace basis ({basis_rows}×{basis_cols}) does not fit a Jacobian of {columns} \
         columns (finite, at least one basis column)"
    )]
    BasisShape {
        /// Columns of the Jacobian (parameters).
        columns: usize,
        /// Rows of the basis.
        basis_rows: usize,
        /// Columns of the basis.
        basis_cols: usize,
    },
    /// A pose index is not a candidate.
    #[error("pose index {index} is out of range ({candidates} candidates)")]
    IndexOutOfRange {
        /// The index (0-based).
        index: usize,
        /// Number of candidates.
        candidates: usize,
    },
    /// The greedy search lost the positive definiteness of its information matrix even after
    /// forming it anew (not seen on finite input within the option ranges).
    #[error("the greedy design became numerically singular after {chosen} of {requested} poses")]
    Degenerate {
        /// Poses chosen when it stopped.
        chosen: usize,
        /// Poses requested.
        requested: usize,
    },
}
