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

/// The words of one line, comments removed.
fn words(source: &str, line: usize) -> Result<Vec<Word>, GcodeError> {
    let b = source.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c == b'(' {
            let close = b[i..].iter().position(|&x| x == b')');
            i += close.ok_or(GcodeError::UnclosedComment { line })? + 1;
        } else if c == b';' {
            break;
        } else if c.is_ascii_alphabetic() {
            let letter = c.to_ascii_uppercase();
            i += 1;
            while i < b.len() && (b[i] == b' ' || b[i] == b'\t') {
                i += 1;
            }
            let begin = i;
            if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
                i += 1;
            }
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            // Only ASCII bytes were consumed, so `begin..i` are char boundaries.
            let number = &source[begin..i];
            let text = format!("{}{number}", letter as char);
            let value = number
                .parse::<f64>()
                .ok()
                .filter(|v| v.abs() <= MAX_WORD)
                .ok_or_else(|| GcodeError::BadNumber {
                    line,
                    word: text.clone(),
                })?;
            out.push(Word {
                letter,
                value,
                text,
            });
        } else {
            // Every byte before `i` is ASCII, so `i` is a char boundary.
            let character = source[i..].chars().next().unwrap_or('?');
            return Err(GcodeError::UnexpectedCharacter { line, character });
        }
    }
    Ok(out)
}

/// What the G word `w` does, or why it is refused.
fn g_word(w: &Word, line: usize) -> Result<GWord, GcodeError> {
    let unsupported = |reason| GcodeError::Unsupported {
        line,
        word: w.text.clone(),
        reason,
    };
    let tenths = (w.value * 10.0).round();
    if (w.value * 10.0 - tenths).abs() > 1e-6 || w.value < 0.0 {
        return Err(unsupported("not a G code"));
    }
    // |value| ≤ MAX_WORD, so the cast is exact.
    let code = tenths as i64;
    Ok(match code {
        0 => GWord::Motion(Motion::Rapid),
        10 => GWord::Motion(Motion::Linear),
        20 => GWord::Motion(Motion::Clockwise),
        30 => GWord::Motion(Motion::CounterClockwise),
        170 | 940 => GWord::Accepted,
        200 => GWord::Units(0.0254),
        210 => GWord::Units(1e-3),
        900 => GWord::Distance(true),
        910 => GWord::Distance(false),
        901 => GWord::ArcDistance(true),
        911 => GWord::ArcDistance(false),
        400 | 490 | 540 | 800 | 980 | 990 | 610 => GWord::Ignored,
        640 => GWord::IgnoredWithP,
        180 | 190 => return Err(unsupported("only arcs in the XY plane (G17) are read")),
        40 => return Err(unsupported("dwell is not supported")),
        280 | 300 => {
            return Err(unsupported(
                "return to a reference position is not supported",
            ));
        }
        410..=422 => return Err(unsupported("cutter compensation is not supported")),
        430..=432 => {
            return Err(unsupported(
                "tool length offsets are not supported: the path is the TCP's",
            ));
        }
        530 => return Err(unsupported("machine coordinates are not supported")),
        550..=599 => {
            return Err(unsupported(
                "only one work offset is known: the options' origin (G54)",
            ));
        }
        730 | 760 | 810..=899 => return Err(unsupported("canned cycles are not supported")),
        920..=923 => return Err(unsupported("coordinate offsets are not supported")),
        930 | 950 => return Err(unsupported("only feed per minute (G94) is read")),
        _ => return Err(unsupported("not in the supported subset")),
    })
}

/// The words of one line set for the reader.
#[derive(Default)]
struct LineWords {
    motion: Option<Motion>,
    units: Option<f64>,
    absolute: Option<bool>,
    absolute_centres: Option<bool>,
    /// X, Y, Z in program units.
    axes: [Option<f64>; 3],
    i: Option<f64>,
    j: Option<f64>,
    r: Option<f64>,
    f: Option<Word>,
    p: Option<Word>,
    p_allowed: bool,
    ignored: Vec<String>,
    end: Option<String>,
    /// For the conflict messages: the word that set each group.
    set_by: [Option<String>; 4],
}

impl LineWords {
    fn read(words: &[Word], line: usize) -> Result<Self, GcodeError> {
        let mut out = Self::default();
        let mut seen = [false; 26];
        for w in words {
            let letter = w.letter;
            if letter != b'G' && letter != b'M' {
                let k = usize::from(letter - b'A');
                if seen[k] {
                    return Err(GcodeError::DuplicateWord {
                        line,
                        letter: letter as char,
                    });
                }
                seen[k] = true;
            }
            match letter {
                b'G' => out.g(w, line)?,
                b'X' | b'Y' | b'Z' => out.axes[usize::from(letter - b'X')] = Some(w.value),
                b'I' => out.i = Some(w.value),
                b'J' => out.j = Some(w.value),
                b'R' => out.r = Some(w.value),
                b'F' => out.f = Some(w.clone()),
                b'P' => out.p = Some(w.clone()),
                b'M' if w.value == 2.0 || w.value == 30.0 => {
                    out.end = Some(w.text.clone());
                    out.ignored.push(w.text.clone());
                }
                b'N' | b'O' | b'M' | b'S' | b'T' => out.ignored.push(w.text.clone()),
                b'K' => {
                    return Err(GcodeError::Unsupported {
                        line,
                        word: w.text.clone(),
                        reason: "K is an arc centre offset of the G18/G19 planes, not read",
                    });
                }
                _ => {
                    return Err(GcodeError::Unsupported {
                        line,
                        word: w.text.clone(),
                        reason: "not a word of the supported subset",
                    });
                }
            }
        }
        if let Some(p) = &out.p {
            if !out.p_allowed {
                return Err(GcodeError::Unsupported {
                    line,
                    word: p.text.clone(),
                    reason: "P is read only with G64 (ignored)",
                });
            }
            out.ignored.push(p.text.clone());
        }
        if out.r.is_some() && (out.i.is_some() || out.j.is_some()) {
            return Err(GcodeError::Conflicting {
                line,
                words: "R and I/J".into(),
            });
        }
        Ok(out)
    }

    fn g(&mut self, w: &Word, line: usize) -> Result<(), GcodeError> {
        let group = match g_word(w, line)? {
            GWord::Motion(m) => {
                self.motion = Some(m);
                0
            }
            GWord::Units(s) => {
                self.units = Some(s);
                1
            }
            GWord::Distance(a) => {
                self.absolute = Some(a);
                2
            }
            GWord::ArcDistance(a) => {
                self.absolute_centres = Some(a);
                3
            }
            GWord::Accepted => return Ok(()),
            GWord::Ignored => {
                self.ignored.push(w.text.clone());
                return Ok(());
            }
            GWord::IgnoredWithP => {
                self.p_allowed = true;
                self.ignored.push(w.text.clone());
                return Ok(());
            }
        };
        if let Some(previous) = self.set_by[group].replace(w.text.clone()) {
            return Err(GcodeError::Conflicting {
                line,
                words: format!("{previous} and {}", w.text),
            });
        }
        Ok(())
    }
}

/// An arc's centre as programmed.
enum Centre {
    /// The centre, robot frame x and y, m.
    Point([f64; 2]),
    /// Signed radius, m.
    Radius(f64),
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

/// The arc (a helix if the heights differ) from `start` to `end` (robot frame, m) about the
/// vertical axis through the centre, clockwise seen from $+Z$ for [`Motion::Clockwise`].
fn arc_segment(
    start: Vec3,
    end: Vec3,
    centre: Centre,
    motion: Motion,
    line: usize,
) -> Result<Segment, GcodeError> {
    let word = motion.word();
    let clockwise = motion == Motion::Clockwise;
    let (s, e) = (start.xy(), end.xy());
    let chord_vec = e - s;
    let chord = chord_vec.norm();
    let full = chord <= JOIN_TOLERANCE;
    let degenerate = GcodeError::DegenerateArc { line, word };
    let c = match centre {
        Centre::Radius(r) => {
            if full || !(r.abs() > JOIN_TOLERANCE) {
                return Err(degenerate);
            }
            if chord > 2.0 * r.abs() + ARC_TOLERANCE {
                return Err(GcodeError::ChordTooLong {
                    line,
                    word,
                    chord_m: chord,
                    radius_m: r.abs(),
                });
            }
            let u = chord_vec / chord;
            let left = nalgebra::Vector2::new(-u.y, u.x);
            let h = (r * r - chord * chord / 4.0).max(0.0).sqrt();
            // The minor arc (R > 0) has its centre on the side it turns to.
            let side = if clockwise == (r > 0.0) { -1.0 } else { 1.0 };
            (s + e) / 2.0 + left * (h * side)
        }
        Centre::Point([x, y]) => {
            let c = nalgebra::Vector2::new(x, y);
            let (r0, r1) = ((s - c).norm(), (e - c).norm());
            if !(r0 > JOIN_TOLERANCE) {
                return Err(degenerate);
            }
            if !((r0 - r1).abs() <= ARC_TOLERANCE) {
                return Err(GcodeError::ArcRadiusMismatch {
                    line,
                    word,
                    start_radius_m: r0,
                    end_radius_m: r1,
                });
            }
            if full {
                c
            } else {
                // The nearest centre equidistant from both ends: on the chord's bisector.
                let u = chord_vec / chord;
                let fitted = c - u * (c - (s + e) / 2.0).dot(&u);
                let deviation = off_circle(s, fitted, c, [r0.min(r1), r0.max(r1)], e, clockwise);
                if !(deviation <= ARC_TOLERANCE) {
                    return Err(GcodeError::ArcEndOffCircle {
                        line,
                        word,
                        deviation_m: deviation,
                    });
                }
                fitted
            }
        }
    };
    let sweep = if full {
        TAU
    } else {
        sweep_between(s - c, e - c, clockwise)
    };
    Ok(Segment::Arc {
        centre: [c.x, c.y, start.z],
        axis: [0.0, 0.0, 1.0],
        start: start.into(),
        sweep: if clockwise { -sweep.abs() } else { sweep },
        rise: end.z - start.z,
    })
}

/// The unsigned angle (rad, in (0, 2π]) from arm `a` to arm `b`, turning clockwise or not.
fn sweep_between(a: nalgebra::Vector2<f64>, b: nalgebra::Vector2<f64>, clockwise: bool) -> f64 {
    let turn = a.perp(&b).atan2(a.dot(&b));
    let sweep = if clockwise { -turn } else { turn }.rem_euclid(TAU);
    if sweep > 0.0 { sweep } else { TAU }
}

/// The largest distance (m) of the arc about `fitted` from `s` to `e` outside the ring about
/// `c` between radii `band`.
fn off_circle(
    s: nalgebra::Vector2<f64>,
    fitted: nalgebra::Vector2<f64>,
    c: nalgebra::Vector2<f64>,
    band: [f64; 2],
    e: nalgebra::Vector2<f64>,
    clockwise: bool,
) -> f64 {
    let arm = s - fitted;
    let sweep = sweep_between(arm, e - fitted, clockwise) * if clockwise { -1.0 } else { 1.0 };
    (0..=32)
        .map(|k| {
            let rot = nalgebra::Rotation2::new(sweep * f64::from(k) / 32.0);
            let d = (fitted + rot * arm - c).norm();
            (band[0] - d).max(d - band[1]).max(0.0)
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::path::TcpPath;
    use std::f64::consts::{FRAC_PI_2, PI};

    const OPTIONS: GcodeOptions = GcodeOptions {
        start: [0.6, 2.1, -0.5],
        origin: [0.5, 2.0, -0.7],
    };

    fn read(text: &str) -> Program {
        parse(text, &OPTIONS).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The program point (mm) in the robot frame (m).
    fn at(x: f64, y: f64, z: f64) -> Vec3 {
        Vec3::from(OPTIONS.origin) + Vec3::new(x, y, z) * 1e-3
    }

    fn assert_near(a: Vec3, b: Vec3, what: &str) {
        // Coordinates of order 1 m, read from decimal text: a few ulps.
        assert!((a - b).norm() < 1e-12, "{what}: {a:?} vs {b:?}");
    }

    fn end_of(segment: &Segment) -> Vec3 {
        let path = TcpPath::new(vec![*segment]).unwrap();
        path.at(path.length())[0]
    }

    fn assert_line(m: &Move, from: Vec3, to: Vec3) {
        let Segment::Line { from: f, to: t } = m.segment else {
            panic!("line {}: not a line: {:?}", m.line, m.segment)
        };
        assert_near(Vec3::from(f), from, "line start");
        assert_near(Vec3::from(t), to, "line end");
    }

    fn assert_arc(m: &Move, centre: Vec3, sweep: f64, end: Vec3) {
        let Segment::Arc {
            centre: c,
            axis,
            start,
            sweep: w,
            rise,
        } = m.segment
        else {
            panic!("line {}: not an arc: {:?}", m.line, m.segment)
        };
        assert_eq!(axis, [0.0, 0.0, 1.0]);
        assert_near(
            Vec3::new(c[0], c[1], 0.0),
            Vec3::new(centre.x, centre.y, 0.0),
            "centre",
        );
        assert!((w - sweep).abs() < 1e-12, "sweep {w} vs {sweep}");
        assert!((start[2] + rise - end.z).abs() < 1e-12, "rise");
        assert_near(end_of(&m.segment), end, "arc end");
    }

    const POCKET: &str = "%
O1000 (pocket 40 x 40 mm, corner radius 10 mm)
N10 G21 G90 G17 G94
N20 G0 Z5. S12000 M3
N30 X10. Y0.
N40 G1 Z-1. F300
N50 G2 X0. Y10. I0. J10. F600
N60 G1 Y30.
N70 G2 X10. Y40. I10. J0.
N80 G1 X30.
N90 G2 X40. Y30. I0. J-10.
N100 G1 Y10.
N110 G2 X30. Y0. I-10. J0.
N120 G3 X20. Y10. I-10. J0. ; lead out
N130 G0 Z5.
N140 M30
%
";

    #[test]
    fn a_pocket_is_read_into_its_lines_and_arcs() {
        let p = read(POCKET);
        let m = &p.moves;
        assert_eq!(m.len(), 12);
        // Z alone: x and y stay where the TCP started.
        let up = Vec3::new(OPTIONS.start[0], OPTIONS.start[1], at(0.0, 0.0, 5.0).z);
        assert_line(&m[0], Vec3::from(OPTIONS.start), up);
        assert_line(&m[1], up, at(10.0, 0.0, 5.0));
        assert_line(&m[2], at(10.0, 0.0, 5.0), at(10.0, 0.0, -1.0));
        assert_arc(&m[3], at(10.0, 10.0, 0.0), -FRAC_PI_2, at(0.0, 10.0, -1.0));
        assert_line(&m[4], at(0.0, 10.0, -1.0), at(0.0, 30.0, -1.0));
        assert_arc(&m[5], at(10.0, 30.0, 0.0), -FRAC_PI_2, at(10.0, 40.0, -1.0));
        assert_line(&m[6], at(10.0, 40.0, -1.0), at(30.0, 40.0, -1.0));
        assert_arc(&m[7], at(30.0, 30.0, 0.0), -FRAC_PI_2, at(40.0, 30.0, -1.0));
        assert_line(&m[8], at(40.0, 30.0, -1.0), at(40.0, 10.0, -1.0));
        assert_arc(&m[9], at(30.0, 10.0, 0.0), -FRAC_PI_2, at(30.0, 0.0, -1.0));
        assert_arc(&m[10], at(20.0, 0.0, 0.0), FRAC_PI_2, at(20.0, 10.0, -1.0));
        assert_line(&m[11], at(20.0, 10.0, -1.0), at(20.0, 10.0, 5.0));
        let lines: Vec<usize> = m.iter().map(|m| m.line).collect();
        assert_eq!(lines, [4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]);
        assert_eq!(m[0].feed, None);
        assert_eq!(m[1].feed, None);
        assert!((m[2].feed.unwrap() - 0.005).abs() < 1e-15, "300 mm/min");
        assert!(
            m[3..11]
                .iter()
                .all(|m| (m.feed.unwrap() - 0.01).abs() < 1e-15)
        );
        assert_eq!(m[11].feed, None);
        // End to end, and the pocket's contour (moves 3..=9) is tangent-continuous.
        let segments: Vec<Segment> = m.iter().map(|m| m.segment).collect();
        TcpPath::new(segments.clone()).unwrap();
        assert!(
            TcpPath::new(segments[3..10].to_vec())
                .unwrap()
                .corners()
                .is_empty()
        );
        let noted: Vec<usize> = p.notes.iter().map(|n| n.line).collect();
        assert_eq!(noted, [2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]);
        assert_eq!(p.notes[2].text, "ignored N20 S12000 M3");
        assert_eq!(p.notes[14].text, "ignored N140 M30");
    }

    #[test]
    fn inch_mode_scales_coordinates_centres_and_feed() {
        let p = read("G20 G0 X1. Y2. Z-.5\nG1 X2 F10\nG2 X1 Y3 I0 J1\nG21 G1 X0 Y0");
        let inch = 0.0254;
        let o = Vec3::from(OPTIONS.origin);
        let p1 = o + Vec3::new(1.0, 2.0, -0.5) * inch;
        let p2 = o + Vec3::new(2.0, 2.0, -0.5) * inch;
        let p3 = o + Vec3::new(1.0, 3.0, -0.5) * inch;
        assert_line(&p.moves[0], Vec3::from(OPTIONS.start), p1);
        assert_line(&p.moves[1], p1, p2);
        assert!((p.moves[1].feed.unwrap() - 10.0 * inch / 60.0).abs() < 1e-15);
        assert_arc(
            &p.moves[2],
            o + Vec3::new(2.0, 3.0, 0.0) * inch,
            -FRAC_PI_2,
            p3,
        );
        assert_line(&p.moves[3], p3, Vec3::new(o.x, o.y, p3.z));
    }

    #[test]
    fn incremental_mode_adds_to_the_position() {
        let p = read("G91 G0 X10 Y10\nG1 X5 F100\nX5 Y-5\nG3 X-10 Y0 I-5 J0\nG90 G0 X0 Y0");
        let s = Vec3::from(OPTIONS.start);
        let mm = |x, y| s + Vec3::new(x, y, 0.0) * 1e-3;
        assert_line(&p.moves[0], s, mm(10.0, 10.0));
        assert_line(&p.moves[1], mm(10.0, 10.0), mm(15.0, 10.0));
        assert_line(&p.moves[2], mm(15.0, 10.0), mm(20.0, 5.0));
        assert_arc(&p.moves[3], mm(15.0, 5.0), PI, mm(10.0, 5.0));
        assert_line(&p.moves[4], mm(10.0, 5.0), Vec3::new(0.5, 2.0, s.z));
    }

    #[test]
    fn r_arcs_take_the_minor_arc_for_positive_r_and_the_major_for_negative() {
        let cases = [
            ("G2", "R10", at(10.0, -10.0, 0.0), -FRAC_PI_2),
            ("G2", "R-10", at(20.0, 0.0, 0.0), -3.0 * FRAC_PI_2),
            ("G3", "R10", at(20.0, 0.0, 0.0), FRAC_PI_2),
            ("G3", "R-10.", at(10.0, -10.0, 0.0), 3.0 * FRAC_PI_2),
        ];
        for (g, r, centre, sweep) in cases {
            let p = read(&format!("G0 X10 Y0 Z0\n{g} X20 Y-10 {r} F600"));
            assert_arc(&p.moves[1], centre, sweep, at(20.0, -10.0, 0.0));
        }
        // A half circle: the chord is the diameter.
        let p = read("G0 X0 Y0 Z0\nG3 X20 Y0 R10 F600");
        assert_arc(&p.moves[1], at(10.0, 0.0, 0.0), PI, at(20.0, 0.0, 0.0));
    }

    #[test]
    fn a_z_word_on_an_arc_makes_a_helix_and_i_j_alone_a_full_circle() {
        let p = read("G0 X10 Y0 Z0\nG3 X10 Y0 Z-2 I-10 J0 F600\nG2 X0 Y10 Z1 I-10\nG2 I5");
        assert_arc(&p.moves[1], at(0.0, 0.0, 0.0), TAU, at(10.0, 0.0, -2.0));
        let Segment::Arc { rise, .. } = p.moves[1].segment else {
            unreachable!()
        };
        assert!((rise + 0.002).abs() < 1e-15);
        assert_arc(
            &p.moves[2],
            at(0.0, 0.0, 0.0),
            -3.0 * FRAC_PI_2,
            at(0.0, 10.0, 1.0),
        );
        assert_arc(&p.moves[3], at(5.0, 10.0, 0.0), -TAU, at(0.0, 10.0, 1.0));
        let segments: Vec<Segment> = p.moves.iter().map(|m| m.segment).collect();
        TcpPath::new(segments).unwrap();
    }

    #[test]
    fn arc_centres_absolute_with_g90_1_and_ends_fitted_within_the_tolerance() {
        let p = read("G0 X10 Y0 Z0\nG90.1 G3 X0 Y10 I0 J0 F600");
        assert_arc(
            &p.moves[1],
            at(0.0, 0.0, 0.0),
            FRAC_PI_2,
            at(0.0, 10.0, 0.0),
        );
        // The end 3 µm off the circle (rounded CAM output): fitted through both ends.
        let p = read("G0 X10 Y0 Z0\nG3 X0 Y10.003 I-10 J0 F600");
        assert_near(
            end_of(&p.moves[1].segment),
            at(0.0, 10.003, 0.0),
            "fitted end",
        );
    }

    #[test]
    fn numbers_letters_and_comments_in_their_usual_forms() {
        let p =
            read("g1 x1. y-.5 z+2 f100 (a comment) ; another\n\n(only a comment)\n  %\nG01X2Y0");
        assert_line(&p.moves[0], Vec3::from(OPTIONS.start), at(1.0, -0.5, 2.0));
        assert_line(&p.moves[1], at(1.0, -0.5, 2.0), at(2.0, 0.0, 2.0));
        assert_eq!(p.moves[1].line, 5);
        assert!(p.notes.is_empty());
    }

    #[test]
    fn ignored_words_give_one_note_per_line() {
        let p = read("N10 G40 G49 G80 G54 M3 S1000 T1\nG64 P0.01 G98\nG0 X1\nG0 X1\nM30\nG0 X2\n%");
        assert_eq!(p.moves.len(), 1);
        let notes: Vec<(usize, &str)> = p.notes.iter().map(|n| (n.line, n.text.as_str())).collect();
        assert_eq!(
            notes,
            [
                (1, "ignored N10 G40 G49 G80 G54 M3 S1000 T1"),
                (2, "ignored G64 G98 P0.01"),
                (4, "G0 of zero length skipped"),
                (5, "ignored M30"),
                (5, "M30 ends the program: the 1 lines after it are not read"),
            ]
        );
    }

    /// Each refused line, as the third line of a program, with the word its error names
    /// and the error's variant.
    const REFUSED: &[(&str, &str, &str)] = &[
        ("G18", "G18", "Unsupported"),
        ("G19 X1", "G19", "Unsupported"),
        ("G4 P1", "G4", "Unsupported"),
        ("G28", "G28", "Unsupported"),
        ("G41 D1", "G41", "Unsupported"),
        ("G42.1 D1", "G42.1", "Unsupported"),
        ("G43 H1", "G43", "Unsupported"),
        ("G55", "G55", "Unsupported"),
        ("G59.1", "G59.1", "Unsupported"),
        ("G53 G0 X1", "G53", "Unsupported"),
        ("G81 X1 Y1 Z-1 R1 F100", "G81", "Unsupported"),
        ("G92 X0", "G92", "Unsupported"),
        ("G93", "G93", "Unsupported"),
        ("G1.5", "G1.5", "Unsupported"),
        ("G-1", "G-1", "Unsupported"),
        ("G1 X1", "G1", "MissingFeed"),
        ("Q1", "Q1", "Unsupported"),
        ("K1", "K1", "Unsupported"),
        ("P1", "P1", "Unsupported"),
        ("G0 X1e400", "E400", "Unsupported"),
        ("G0 XNaN", "X", "BadNumber"),
        ("G0 X-", "X-", "BadNumber"),
        ("G0 X.", "X.", "BadNumber"),
        ("G0 X1000000001", "X1000000001", "BadNumber"),
        ("G1 X1 F0", "F0", "NonPositiveFeed"),
        ("G1 X1 F-5", "F-5", "NonPositiveFeed"),
        ("G2 X10 Y0 I3 J0 F100", "G2", "ArcRadiusMismatch"),
        ("G3 X10 Y0 R2 F100", "G3", "ChordTooLong"),
        ("G2 X0 Y0 R5 F100", "G2", "DegenerateArc"),
        ("G2 X0 Y0 I0 J0 F100", "G2", "DegenerateArc"),
        ("G2 X1 Y1 F100", "G2", "MissingArcCentre"),
        ("G2 X1 R1 I1 F100", "R and I/J", "Conflicting"),
        ("G1 X1 I1 F100", "I1", "Unsupported"),
        ("G0 X1 X2", "X appears twice", "DuplicateWord"),
        ("G0 G1 X1", "G0 and G1", "Conflicting"),
        ("G20 G21", "G20 and G21", "Conflicting"),
        ("G1 X1 F100 (unclosed", "not closed", "UnclosedComment"),
        ("#1=5", "'#'", "UnexpectedCharacter"),
        ("G0 X1 ü", "'ü'", "UnexpectedCharacter"),
        ("/G0 X1", "'/'", "UnexpectedCharacter"),
    ];

    #[test]
    fn every_refusal_names_its_line_and_word() {
        for (text, word, variant) in REFUSED {
            let program = format!("G21 G90\nG0 X0 Y0 Z0\n{text}\nG0 X5");
            let e = parse(&program, &OPTIONS).expect_err(text);
            assert!(format!("{e:?}").starts_with(variant), "{text}: {e:?}");
            let message = e.to_string();
            assert!(message.starts_with("line 3: "), "{text}: {message}");
            assert!(message.contains(word), "{text}: {message}");
        }
        let e = parse("G21\nX1", &OPTIONS).unwrap_err();
        assert_eq!(e, GcodeError::NoMotionMode { line: 2 });
    }

    #[test]
    fn a_nearly_full_circle_missing_its_start_is_refused_not_bent() {
        // The end 4 µm outside and 4 µm before the start: the radius differs by 4 µm (within
        // the tolerance), but the circle through both ends is 7 mm away.
        let e = parse("G0 X10 Y0 Z0\nG3 X10.004 Y-0.004 I-10 J0 F600", &OPTIONS).unwrap_err();
        assert!(
            matches!(e, GcodeError::ArcEndOffCircle { line: 2, .. }),
            "{e}"
        );
    }

    #[test]
    fn hostile_input_gives_errors() {
        for text in ["", "\n\n", "%\n%", "(nothing)\n; at all", "G21 G90 F100"] {
            assert!(
                matches!(parse(text, &OPTIONS), Err(GcodeError::Empty { .. })),
                "{text:?}"
            );
        }
        let huge = format!("G0 X{}", "9".repeat(400));
        assert!(matches!(
            parse(&huge, &OPTIONS),
            Err(GcodeError::BadNumber { line: 1, .. })
        ));
        // The largest number accepted still gives finite segments.
        let p = read("G0 X1000000000 Y-1000000000\nG1 X-1000000000 F1000000000");
        assert!(
            p.moves
                .iter()
                .all(|m| TcpPath::new(vec![m.segment]).is_ok())
        );
        let mut bad = OPTIONS;
        bad.origin[1] = f64::NAN;
        assert!(matches!(
            parse("G0 X1", &bad),
            Err(GcodeError::BadOption {
                line: 0,
                option: "origin",
                ..
            })
        ));
    }

    proptest::proptest! {
        #[test]
        fn no_input_panics(text in "\\PC{0,200}") {
            let _ = parse(&text, &OPTIONS);
        }

        #[test]
        fn no_gcode_like_input_panics(
            text in "([GXYZIJRFgxyz] ?[-+]?[0-9]{0,4}\\.?[0-9]{0,3} ?\\n?){0,24}"
        ) {
            if let Ok(p) = parse(&text, &OPTIONS) {
                let segments = p.moves.iter().map(|m| m.segment).collect();
                let path = TcpPath::new(segments);
                proptest::prop_assert!(path.is_ok(), "{:?}: {:?}", path, p.moves);
            }
        }
    }
}
