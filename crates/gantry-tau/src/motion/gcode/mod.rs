//! A small G-code subset, as a CAM tool writes it, read into TCP moves ([`parse`]).
//!
//! Robot frame, m, s. A program coordinate $X$ (in the program's units) is the robot-frame
//! coordinate $x = \mathrm{origin}_x + X\,\mathrm{scale}$, scale $10^{-3}$ (G21, mm) or $0.0254$
//! (G20, inch); Y and Z likewise. F is in units per minute; a move's feed is in m/s.
//!
//! | words | meaning |
//! |---|---|
//! | G0, G1 | rapid move (planned at the drives' limits), line at feed F |
//! | G2, G3 | clockwise / counter-clockwise arc in the XY plane seen from $+Z$; centre by I, J (offsets from the start, G91.1, default; absolute with G90.1) or by R ($R<0$: the arc > 180°); a Z word makes a helix; I/J with the end at the start is a full circle |
//! | G17, G94 | XY plane, feed per minute (the only plane and feed mode: accepted) |
//! | G20, G21 | inch, mm (default): every coordinate word, I, J, R and F |
//! | G90, G91 | absolute (default), incremental coordinates |
//! | G90.1, G91.1 | absolute, incremental (default) arc centres |
//! | X Y Z I J R F | words of the moves; motion modes and F are modal |
//!
//! Ignored, with one [`Note`] per line naming them: N, O (numbers), M (machine functions; M2
//! and M30 end the program), S, T, and G40 (cutter compensation off), G49 (tool length offset
//! off), G80 (canned cycle off), G98/G99 (canned-cycle return), G61/G64 with its P (path
//! control: blending is [`super::blend`]'s tolerance), G54 (the first work offset: its origin is
//! [`GcodeOptions::origin`]). Each cancels a mode this subset never enters, or names the
//! coordinate system the options already give.
//!
//! Refused with a [`GcodeError`] naming the 1-based line and the word: G18/G19, G4 (dwell),
//! G28/G30, G41/G42 (cutter compensation), G43 (tool length), G53, G55–G59 (other work offsets),
//! G73/G76/G81–G89 (canned cycles), G92, G93/G95, any other G, K, P (outside G64), any other
//! letter (also an exponent: `X1e3` reads `X1` then the unknown word `E3`), `#`/`[`
//! expressions, a G1/G2/G3 before any F, an arc whose end is off its circle by more than
//! [`ARC_TOLERANCE`], an R arc whose chord exceeds $2|R|$.
//!
//! A G0/G1 to where the TCP already is (within [`super::path::JOIN_TOLERANCE`]) is skipped with
//! a note: CAM output repeats points, and a zero-length segment is not a path.

use crate::math::Vec3;
use crate::motion::path::{JOIN_TOLERANCE, Segment};
use std::f64::consts::TAU;

mod arc;
mod error;
mod words;

use arc::{Centre, arc_segment};
pub use error::GcodeError;
use words::{LineWords, words};

/// How far (m) an arc's programmed end may lie off its circle: the radius at the end may differ
/// from the radius at the start by this much (5 µm ≈ 0.0002 in, twice the rounding of a
/// four-decimal inch program). The arc is then fitted through both ends.
pub const ARC_TOLERANCE: f64 = 5e-6;

/// The largest magnitude of a word's number, in the program's units (1e9 mm = 1000 km): a larger
/// one is a typo or an attack, and refusing it keeps every later product finite.
pub const MAX_WORD: f64 = 1e9;

/// The largest magnitude of an option coordinate, m.
pub const MAX_OPTION: f64 = 1e6;

/// Where the program starts and where its origin lies.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GcodeOptions {
    /// TCP position before the program's first move, robot frame, m (default 0).
    pub start: [f64; 3],
    /// Work offset: the robot-frame position of the program's origin, m (default 0).
    pub origin: [f64; 3],
}

/// A parsed program: the moves in order, and what was ignored.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Program {
    /// The moves, end to end from [`GcodeOptions::start`].
    pub moves: Vec<Move>,
    /// Words and lines read but not used by the planner.
    pub notes: Vec<Note>,
}

/// One move of a program.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Move {
    /// The TCP's path, robot frame, m.
    pub segment: Segment,
    /// TCP speed, m/s; `None` for a rapid (G0), planned at the drives' limits.
    pub feed: Option<f64>,
    /// 1-based source line.
    pub line: usize,
}

/// Something read but not used.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Note {
    /// 1-based source line.
    pub line: usize,
    /// What was ignored, and why.
    pub text: String,
}

/// The motion modes (modal group 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Motion {
    Rapid,
    Linear,
    Clockwise,
    CounterClockwise,
}

impl Motion {
    fn word(self) -> &'static str {
        match self {
            Self::Rapid => "G0",
            Self::Linear => "G1",
            Self::Clockwise => "G2",
            Self::CounterClockwise => "G3",
        }
    }
}

/// A letter with its number, as written.
#[derive(Debug, Clone, PartialEq)]
struct Word {
    letter: u8,
    value: f64,
    text: String,
}

/// What a G word does.
enum GWord {
    Motion(Motion),
    /// Metres per program unit.
    Units(f64),
    /// Absolute coordinates?
    Distance(bool),
    /// Absolute arc centres?
    ArcDistance(bool),
    Accepted,
    Ignored,
    /// Ignored, and it reads a P word.
    IgnoredWithP,
}

/// The program's modes and position between lines.
struct Reader {
    /// Robot frame, m.
    position: Vec3,
    origin: Vec3,
    /// m per program unit.
    scale: f64,
    absolute: bool,
    absolute_centres: bool,
    motion: Option<Motion>,
    /// m/s.
    feed: Option<f64>,
    program: Program,
}

/// The moves of `text`, a G-code program in the subset of the module doc, from
/// `options.start`, its coordinates placed at `options.origin` (robot frame, m).
///
/// # Errors
/// [`GcodeError`] naming the 1-based line and the word refused; `line` 0 for a bad option;
/// [`GcodeError::Empty`] when no line moves the TCP.
pub fn parse(text: &str, options: &GcodeOptions) -> Result<Program, GcodeError> {
    for (option, v) in [("start", options.start), ("origin", options.origin)] {
        if let Some(&value) = v.iter().find(|c| !(c.abs() <= MAX_OPTION)) {
            return Err(GcodeError::BadOption {
                line: 0,
                option,
                value,
            });
        }
    }
    let mut reader = Reader {
        position: Vec3::from(options.start),
        origin: Vec3::from(options.origin),
        scale: 1e-3,
        absolute: true,
        absolute_centres: false,
        motion: None,
        feed: None,
        program: Program {
            moves: Vec::new(),
            notes: Vec::new(),
        },
    };
    let lines: Vec<&str> = text.lines().collect();
    for (i, source) in lines.iter().enumerate() {
        if source.trim_start().starts_with('%') {
            continue;
        }
        let words = words(source, i + 1)?;
        if let Some(end) = reader.line(&words, i + 1)? {
            let rest = lines[i + 1..]
                .iter()
                .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('%'))
                .count();
            if rest > 0 {
                reader.program.notes.push(Note {
                    line: i + 1,
                    text: format!("{end} ends the program: the {rest} lines after it are not read"),
                });
            }
            break;
        }
    }
    if reader.program.moves.is_empty() {
        return Err(GcodeError::Empty { line: lines.len() });
    }
    Ok(reader.program)
}

impl Reader {
    /// Reads one line; returns the program-end word if the line ends the program.
    fn line(&mut self, words: &[Word], line: usize) -> Result<Option<String>, GcodeError> {
        let lw = LineWords::read(words, line)?;
        if let Some(s) = lw.units {
            self.scale = s;
        }
        if let Some(a) = lw.absolute {
            self.absolute = a;
        }
        if let Some(a) = lw.absolute_centres {
            self.absolute_centres = a;
        }
        if let Some(f) = &lw.f {
            if !(f.value > 0.0) {
                return Err(GcodeError::NonPositiveFeed {
                    line,
                    word: f.text.clone(),
                });
            }
            self.feed = Some(f.value * self.scale / 60.0);
        }
        if let Some(m) = lw.motion {
            self.motion = Some(m);
        }
        if !lw.ignored.is_empty() {
            self.program.notes.push(Note {
                line,
                text: format!("ignored {}", lw.ignored.join(" ")),
            });
        }
        let has_axes = lw.axes.iter().any(Option::is_some);
        let has_centre = lw.i.is_some() || lw.j.is_some() || lw.r.is_some();
        if has_axes || has_centre {
            self.motion_line(&lw, line)?;
        }
        Ok(lw.end)
    }

    fn motion_line(&mut self, lw: &LineWords, line: usize) -> Result<(), GcodeError> {
        let motion = self.motion.ok_or(GcodeError::NoMotionMode { line })?;
        let arc = matches!(motion, Motion::Clockwise | Motion::CounterClockwise);
        let centre_word = [('I', lw.i), ('J', lw.j), ('R', lw.r)]
            .iter()
            .find_map(|&(c, v)| v.map(|v| format!("{c}{v}")));
        if let (false, Some(word)) = (arc, centre_word) {
            return Err(GcodeError::Unsupported {
                line,
                word,
                reason: "I, J and R are read only with G2/G3",
            });
        }
        let mut target = self.position;
        for (k, v) in lw.axes.iter().enumerate() {
            if let Some(v) = v {
                target[k] = if self.absolute {
                    self.origin[k] + v * self.scale
                } else {
                    target[k] + v * self.scale
                };
            }
        }
        let feed = match motion {
            Motion::Rapid => None,
            _ => Some(self.feed.ok_or(GcodeError::MissingFeed {
                line,
                word: motion.word(),
            })?),
        };
        let segment = if arc {
            if (target.xy() - self.position.xy()).norm() <= JOIN_TOLERANCE {
                // A full circle ends exactly where it starts.
                target.x = self.position.x;
                target.y = self.position.y;
            }
            let centre = if let Some(r) = lw.r {
                Centre::Radius(r * self.scale)
            } else if lw.i.is_some() || lw.j.is_some() {
                let (i, j) = (lw.i.unwrap_or(0.0), lw.j.unwrap_or(0.0));
                let base = if self.absolute_centres {
                    self.origin
                } else {
                    self.position
                };
                Centre::Point([base.x + i * self.scale, base.y + j * self.scale])
            } else {
                return Err(GcodeError::MissingArcCentre {
                    line,
                    word: motion.word(),
                });
            };
            arc_segment(self.position, target, centre, motion, line)?
        } else {
            if (target - self.position).norm() <= JOIN_TOLERANCE {
                self.program.notes.push(Note {
                    line,
                    text: format!("{} of zero length skipped", motion.word()),
                });
                return Ok(());
            }
            Segment::Line {
                from: self.position.into(),
                to: target.into(),
            }
        };
        self.program.moves.push(Move {
            segment,
            feed,
            line,
        });
        self.position = target;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
