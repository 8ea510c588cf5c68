//! Seeded mutations: extreme `f64` values, vectors, and byte/line/number edits of text inputs.

use gantry_tau::math::Vec3;
use rand::Rng;
use rand::rngs::StdRng;

/// An extreme `f64`: ±0, subnormals, the smallest normal, ε, 1e±155, 1e±308, `f64::MAX`, NaN,
/// ±inf, or a random magnitude between 1e-320 and 1e308.
pub fn extreme(rng: &mut StdRng) -> f64 {
    let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    match rng.random_range(0..16u8) {
        0 => 0.0,
        1 => -0.0,
        2 => sign * f64::from_bits(rng.random_range(1..(1u64 << 52))),
        3 => sign * f64::MIN_POSITIVE,
        4 => sign * 1e308,
        5 => sign * f64::MAX,
        6 => f64::NAN,
        7 => sign * f64::INFINITY,
        8 => sign * f64::EPSILON,
        9 | 10 => sign * 10f64.powf(rng.random_range(-320.0..308.0)),
        11 => sign * 10f64.powi(rng.random_range(-20..20)),
        12 => sign * 1e155,
        13 => sign * 1e-155,
        14 => sign * 1e16,
        _ => sign * rng.random::<f64>(),
    }
}

/// `centre + U(-spread, spread)` per component.
pub fn near(rng: &mut StdRng, centre: &Vec3, spread: f64) -> Vec3 {
    Vec3::from_fn(|i, _| centre[i] + spread * rng.random_range(-1.0..=1.0))
}

/// `base` with each component replaced by an [`extreme`] value with probability `p`.
pub fn spoil(rng: &mut StdRng, base: Vec3, p: f64) -> Vec3 {
    Vec3::from_fn(|i, _| {
        if rng.random_bool(p) {
            extreme(rng)
        } else {
            base[i]
        }
    })
}

/// Text of an extreme number as a user might write it (including TOML's `nan`/`inf`).
pub fn extreme_number_text(rng: &mut StdRng) -> String {
    const WORDS: [&str; 22] = [
        "nan",
        "inf",
        "-inf",
        "+inf",
        "1e308",
        "1.8e308",
        "-1e308",
        "1e-320",
        "4.9e-324",
        "0",
        "-0",
        "0.0",
        "-0.0",
        "1e200",
        "1e155",
        "1e154",
        "2.2250738585072014e-308",
        "1e16",
        "1e-10",
        "9007199254740993",
        "18446744073709551615",
        "-1",
    ];
    if rng.random_bool(0.5) {
        WORDS[rng.random_range(0..WORDS.len())].to_owned()
    } else {
        format!("{:e}", extreme(rng))
    }
}

/// Spans `(start, end)` of the number tokens of `text` (a digit run with its sign, dot and
/// exponent).
fn number_spans(text: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i < text.len() {
        let starts = text[i].is_ascii_digit()
            && (i == 0 || !(text[i - 1].is_ascii_alphanumeric() || text[i - 1] == b'_'));
        if starts {
            let mut s = i;
            if s > 0 && (text[s - 1] == b'-' || text[s - 1] == b'+') {
                s -= 1;
            }
            let mut e = i;
            while e < text.len()
                && (text[e].is_ascii_digit()
                    || matches!(text[e], b'.' | b'e' | b'E' | b'_')
                    || ((text[e] == b'-' || text[e] == b'+') && matches!(text[e - 1], b'e' | b'E')))
            {
                e += 1;
            }
            spans.push((s, e));
            i = e;
        } else {
            i += 1;
        }
    }
    spans
}

/// Largest mutated input, bytes.
const MAX_LEN: usize = 256 * 1024;

/// How a text is mutated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TextMutation {
    /// Number tokens replaced by extreme numbers.
    ExtremeNumbers,
    /// Number tokens scaled by powers of ten, negated or set to ±0 (values a careless user
    /// writes, within ±20 decades).
    ScaledNumbers,
    /// Byte and line edits: deletions, insertions of syntax and dictionary tokens, duplicated,
    /// swapped and dropped lines, flipped bytes.
    Structure,
}

/// `seed` mutated `1..=max_edits` times by `how`; `dict` supplies tokens for insertions.
pub fn mutate_text(
    rng: &mut StdRng,
    seed: &str,
    how: TextMutation,
    dict: &[&str],
    max_edits: usize,
) -> String {
    let mut t: Vec<u8> = seed.as_bytes().to_vec();
    let edits = rng.random_range(1..=max_edits.max(1));
    for _ in 0..edits {
        match how {
            TextMutation::ExtremeNumbers | TextMutation::ScaledNumbers => {
                let spans = number_spans(&t);
                if spans.is_empty() {
                    continue;
                }
                let (s, e) = spans[rng.random_range(0..spans.len())];
                let new = if how == TextMutation::ExtremeNumbers {
                    extreme_number_text(rng)
                } else {
                    let old: f64 = std::str::from_utf8(&t[s..e])
                        .ok()
                        .and_then(|x| x.replace('_', "").parse().ok())
                        .unwrap_or(1.0);
                    let v = match rng.random_range(0..5u8) {
                        0 => -old,
                        1 => 0.0,
                        2 => old * 10f64.powi(rng.random_range(-20..=20)),
                        3 => old * (1.0 + rng.random_range(-1.0..1.0)),
                        _ => old + rng.random_range(-10.0..10.0),
                    };
                    format!("{v:?}")
                };
                t.splice(s..e, new.into_bytes());
            }
            TextMutation::Structure => structure_edit(rng, &mut t, dict),
        }
        t.truncate(MAX_LEN);
    }
    String::from_utf8_lossy(&t).into_owned()
}

fn structure_edit(rng: &mut StdRng, t: &mut Vec<u8>, dict: &[&str]) {
    let len = t.len();
    let pos = |rng: &mut StdRng| {
        if len == 0 {
            0
        } else {
            rng.random_range(0..=len)
        }
    };
    match rng.random_range(0..9u8) {
        0 if len > 0 => {
            let s = rng.random_range(0..len);
            let e = (s + rng.random_range(1..=16)).min(len);
            t.drain(s..e);
        }
        1 if !dict.is_empty() => {
            let p = pos(rng);
            let w = dict[rng.random_range(0..dict.len())];
            t.splice(p..p, w.bytes());
        }
        2 => {
            const SYNTAX: [&str; 14] = [
                "[", "]", "[[", "]]", "=", ",", "\"", "'", "\n", "#", "{", "}", ".", "\u{feff}",
            ];
            let p = pos(rng);
            t.splice(p..p, SYNTAX[rng.random_range(0..SYNTAX.len())].bytes());
        }
        3 if len > 0 => {
            let p = rng.random_range(0..len);
            t[p] = rng.random_range(0..=255u8);
        }
        4 => {
            // Deep nesting (a parser's recursion), e.g. `a = [[[[...`.
            let depth = rng.random_range(1..=5000);
            let p = pos(rng);
            let open = if rng.random_bool(0.5) { "[" } else { "{a=" };
            t.splice(p..p, open.repeat(depth).bytes());
        }
        _ => line_edit(rng, t),
    }
}

fn line_edit(rng: &mut StdRng, t: &mut Vec<u8>) {
    let text = String::from_utf8_lossy(t).into_owned();
    let mut lines: Vec<&str> = text.split('\n').collect();
    if lines.is_empty() {
        return;
    }
    let i = rng.random_range(0..lines.len());
    let j = rng.random_range(0..lines.len());
    match rng.random_range(0..4u8) {
        0 => {
            let copies = rng.random_range(1..=8);
            for _ in 0..copies {
                lines.insert(i, lines[i]);
            }
        }
        1 => {
            lines.remove(i);
        }
        2 => lines.swap(i, j),
        _ => {
            let l = lines[i];
            let cut = rng.random_range(0..=l.len());
            let cut = (0..=cut)
                .rev()
                .find(|c| l.is_char_boundary(*c))
                .unwrap_or(0);
            lines[i] = &l[..cut];
        }
    }
    *t = lines.join("\n").into_bytes();
}

/// The first number in `debug` (a `{:?}` rendering) that is not finite: a `NaN`/`inf` token
/// outside string literals, with its context. A `+inf` in a field whose name contains
/// `condition` is accepted: the condition number of a singular matrix is +inf by definition;
/// so is one in a `std_dev` list (documented `+inf` for an unidentifiable parameter).
pub fn non_finite_in(debug: &str) -> Option<String> {
    let b = debug.as_bytes();
    let mut i = 0;
    let mut last_field = "";
    while i < b.len() {
        if b[i] == b'"' {
            // Skip a string literal (Debug escapes `"` and `\` inside it).
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
        } else if b[i].is_ascii_alphanumeric() || b[i] == b'_' {
            let s = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            let tok = &debug[s..i];
            if debug[i..].starts_with(": ") {
                last_field = tok;
            }
            let negative = s > 0 && b[s - 1] == b'-';
            let condition_inf = tok == "inf"
                && !negative
                && (last_field.contains("condition") || last_field == "std_dev");
            if (tok == "NaN" || tok == "inf") && !condition_inf {
                let from = (0..=s.saturating_sub(60))
                    .rev()
                    .find(|c| debug.is_char_boundary(*c))
                    .unwrap_or(0);
                let to = (i..=(i + 20).min(debug.len()))
                    .find(|c| debug.is_char_boundary(*c))
                    .unwrap_or(debug.len());
                return Some(format!("…{}…", &debug[from..to]));
            }
        } else {
            i += 1;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn finds_numbers_and_non_finite_tokens() {
        let spans = number_spans(b"a = -1.5e-3\nb = [2, x3, 4_0]");
        assert_eq!(spans, vec![(4, 11), (17, 18), (24, 27)]);
        assert!(non_finite_in("Foo { a: 1.0, b: NaN }").is_some());
        assert!(non_finite_in("Foo { a: -inf }").is_some());
        assert!(non_finite_in("Foo { info: 1.0, infinite: false }").is_none());
        assert!(non_finite_in("Foo { name: \"nan, inf \\\" NaN\", x: 1.0 }").is_none());
        assert!(non_finite_in("Foo { condition_number: inf, b: 1.0 }").is_none());
        assert!(non_finite_in("Foo { condition_number: -inf }").is_some());
        assert!(non_finite_in("Foo { condition_number: NaN }").is_some());
        assert!(non_finite_in("Foo { std_dev: [1.0, inf], x: 1.0 }").is_none());
        assert!(non_finite_in("Foo { std_dev: [1.0, NaN] }").is_some());
        assert!(non_finite_in("Foo { std_dev: [1.0], x: inf }").is_some());
    }

    #[test]
    fn mutations_are_reproducible() {
        let seed = "a = 1.0\nb = [1, 2, 3]\n";
        for how in [
            TextMutation::ExtremeNumbers,
            TextMutation::ScaledNumbers,
            TextMutation::Structure,
        ] {
            let a = mutate_text(&mut StdRng::seed_from_u64(7), seed, how, &["x"], 4);
            let b = mutate_text(&mut StdRng::seed_from_u64(7), seed, how, &["x"], 4);
            assert_eq!(a, b);
        }
    }
}
