//! The three orthogonal views of the world frame that the workspace and robot figures draw.

/// A plane of the world frame: the two axes drawn and the one looked along.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// x-y (looking along z).
    Xy,
    /// x-z (looking along y).
    Xz,
    /// y-z (looking along x).
    Yz,
}

/// Axis names by index (0 = x, 1 = y, 2 = z).
pub(crate) const AXIS: [&str; 3] = ["x", "y", "z"];

impl View {
    /// The three views.
    pub const ALL: [Self; 3] = [Self::Xy, Self::Xz, Self::Yz];

    /// `(horizontal, vertical, fixed)` axis indices (0 = x, 1 = y, 2 = z).
    #[must_use]
    pub fn axes(self) -> (usize, usize, usize) {
        match self {
            Self::Xy => (0, 1, 2),
            Self::Xz => (0, 2, 1),
            Self::Yz => (1, 2, 0),
        }
    }

    /// "x-y", "x-z" or "y-z".
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Xy => "x-y",
            Self::Xz => "x-z",
            Self::Yz => "y-z",
        }
    }
}
