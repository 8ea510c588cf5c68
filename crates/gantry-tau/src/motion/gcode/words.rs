//! The words of a line: comments, letters and numbers, and the G words the subset knows.

use super::*;

/// The words of one line, comments removed.
pub(super) fn words(source: &str, line: usize) -> Result<Vec<Word>, GcodeError> {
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
pub(super) fn g_word(w: &Word, line: usize) -> Result<GWord, GcodeError> {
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
pub(super) struct LineWords {
    pub(super) motion: Option<Motion>,
    pub(super) units: Option<f64>,
    pub(super) absolute: Option<bool>,
    pub(super) absolute_centres: Option<bool>,
    /// X, Y, Z in program units.
    pub(super) axes: [Option<f64>; 3],
    pub(super) i: Option<f64>,
    pub(super) j: Option<f64>,
    pub(super) r: Option<f64>,
    pub(super) f: Option<Word>,
    pub(super) p: Option<Word>,
    pub(super) p_allowed: bool,
    pub(super) ignored: Vec<String>,
    pub(super) end: Option<String>,
    /// For the conflict messages: the word that set each group.
    pub(super) set_by: [Option<String>; 4],
}

impl LineWords {
    pub(super) fn read(words: &[Word], line: usize) -> Result<Self, GcodeError> {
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

    pub(super) fn g(&mut self, w: &Word, line: usize) -> Result<(), GcodeError> {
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
