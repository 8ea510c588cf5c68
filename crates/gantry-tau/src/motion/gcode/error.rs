//! Why a G-code program cannot be read.

use super::{ARC_TOLERANCE, MAX_OPTION, MAX_WORD};

/// Why a program cannot be read. `line` is 1-based; 0 means the options.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GcodeError {
    /// An option coordinate is not finite or exceeds [`MAX_OPTION`].
    #[error("option {option} = {value} is not a finite coordinate within {MAX_OPTION} m")]
    BadOption {
        /// Always 0: before the program.
        line: usize,
        /// `start` or `origin`.
        option: &'static str,
        /// The offending coordinate.
        value: f64,
    },
    /// A word or letter this subset does not read.
    #[error("line {line}: {word}: {reason}")]
    Unsupported {
        /// 1-based line.
        line: usize,
        /// The word as written (letter upper-cased).
        word: String,
        /// Why it is refused.
        reason: &'static str,
    },
    /// A letter without a number, or a number that is not finite or exceeds [`MAX_WORD`].
    #[error("line {line}: {word}: not a number within ±{MAX_WORD}")]
    BadNumber {
        /// 1-based line.
        line: usize,
        /// The word as written.
        word: String,
    },
    /// A character that starts no word (`#`, `[`, `/`, …).
    #[error("line {line}: unexpected character {character:?}")]
    UnexpectedCharacter {
        /// 1-based line.
        line: usize,
        /// The character.
        character: char,
    },
    /// A `(` comment without its `)`.
    #[error("line {line}: the comment is not closed")]
    UnclosedComment {
        /// 1-based line.
        line: usize,
    },
    /// The same letter twice on a line (G and M excepted).
    #[error("line {line}: {letter} appears twice")]
    DuplicateWord {
        /// 1-based line.
        line: usize,
        /// The letter.
        letter: char,
    },
    /// Two words that exclude each other (two motions, G20 and G21, R with I/J).
    #[error("line {line}: {words} cannot be on one line")]
    Conflicting {
        /// 1-based line.
        line: usize,
        /// The words.
        words: String,
    },
    /// F zero or negative.
    #[error("line {line}: {word}: the feed must be positive")]
    NonPositiveFeed {
        /// 1-based line.
        line: usize,
        /// The word as written.
        word: String,
    },
    /// A feed move (G1, G2, G3) before any F.
    #[error("line {line}: {word} before any F: no feed")]
    MissingFeed {
        /// 1-based line.
        line: usize,
        /// The motion word (G1, G2 or G3).
        word: &'static str,
    },
    /// Coordinates before any G0/G1/G2/G3.
    #[error("line {line}: coordinates before any motion word (G0, G1, G2, G3)")]
    NoMotionMode {
        /// 1-based line.
        line: usize,
    },
    /// G2/G3 without I, J or R.
    #[error("line {line}: {word} without I, J or R: no centre")]
    MissingArcCentre {
        /// 1-based line.
        line: usize,
        /// G2 or G3.
        word: &'static str,
    },
    /// The arc's start lies on its centre, or an R arc ends where it starts or has R = 0.
    #[error("line {line}: {word}: the arc has no radius or no end")]
    DegenerateArc {
        /// 1-based line.
        line: usize,
        /// G2 or G3.
        word: &'static str,
    },
    /// The arc's radius at its start and at its end differ by more than [`ARC_TOLERANCE`].
    #[error(
        "line {line}: {word}: the radius is {start_radius_m:.6} m at the start and \
         {end_radius_m:.6} m at the end (tolerance {ARC_TOLERANCE} m)"
    )]
    ArcRadiusMismatch {
        /// 1-based line.
        line: usize,
        /// G2 or G3.
        word: &'static str,
        /// Distance from the centre to the start, m.
        start_radius_m: f64,
        /// Distance from the centre to the end, m.
        end_radius_m: f64,
    },
    /// Fitting the arc through both ends moves it off the programmed circle by more than
    /// [`ARC_TOLERANCE`] (a nearly full circle whose end misses its start).
    #[error(
        "line {line}: {word}: the arc through both ends leaves the circle by {deviation_m:.3e} m"
    )]
    ArcEndOffCircle {
        /// 1-based line.
        line: usize,
        /// G2 or G3.
        word: &'static str,
        /// Largest distance of the fitted arc from the programmed circle, m.
        deviation_m: f64,
    },
    /// An R arc whose chord is longer than its diameter.
    #[error("line {line}: {word}: the chord {chord_m:.6} m exceeds the diameter 2·{radius_m:.6} m")]
    ChordTooLong {
        /// 1-based line.
        line: usize,
        /// G2 or G3.
        word: &'static str,
        /// Start to end, in the XY plane, m.
        chord_m: f64,
        /// |R|, m.
        radius_m: f64,
    },
    /// The program has no move.
    #[error("no move in the program ({line} lines)")]
    Empty {
        /// The number of lines read.
        line: usize,
    },
}
