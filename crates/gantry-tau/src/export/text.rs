//! Number and element formatting shared by the exporters, and the point-mass conventions
//! (`docs/export.md`).

use nalgebra::UnitQuaternion;

use crate::math::{Mat3, Vec3};

/// The mass written for a massless body, kg (MuJoCo rejects moving bodies without mass).
pub const MIN_MASS: f64 = 1e-9;

/// The smallest principal inertia written, kg m².
pub const MIN_INERTIA: f64 = 1e-12;

/// A mass as written: at least [`MIN_MASS`].
pub(super) fn mass(m: f64) -> f64 {
    m.max(MIN_MASS)
}

/// $\tfrac25 m r^2$, at least [`MIN_INERTIA`].
pub(super) fn sphere(m: f64, r: f64) -> f64 {
    (0.4 * mass(m) * r * r).max(MIN_INERTIA)
}

/// The plate's inertia about its centre of mass: the file's when it is positive definite, else
/// the file's plus the sphere's.
pub(super) fn plate_inertia(inertia: &Mat3, m: f64, r: f64) -> Mat3 {
    let definite = inertia
        .cholesky()
        .is_some_and(|c| c.l().diagonal().iter().all(|d| d * d >= MIN_INERTIA));
    if definite {
        *inertia
    } else {
        inertia + Mat3::identity() * sphere(m, r)
    }
}

/// A number as MuJoCo reads it back exactly (Rust's shortest round-trip form; exponent notation
/// for very small and very large magnitudes).
pub(super) fn num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-4..1e7).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `x y z`.
pub(super) fn vec(v: &Vec3) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

/// `v v v`.
pub(super) fn triple(v: f64) -> String {
    let s = num(v);
    format!("{s} {s} {s}")
}

/// `w x y z` (MuJoCo's order).
pub(super) fn quaternion(q: &UnitQuaternion<f64>) -> String {
    format!("{} {} {} {}", num(q.w), num(q.i), num(q.j), num(q.k))
}

/// `ixx iyy izz ixy ixz iyz` (MuJoCo's `fullinertia`).
pub(super) fn full_inertia(i: &Mat3) -> String {
    format!(
        "{} {} {} {} {} {}",
        num(i[(0, 0)]),
        num(i[(1, 1)]),
        num(i[(2, 2)]),
        num(i[(0, 1)]),
        num(i[(0, 2)]),
        num(i[(1, 2)])
    )
}

/// `s` as the text of an XML 1.0 attribute value between double quotes (or of an element):
/// `&`, `<`, `>`, `"` and `'` as entities; tab, newline and carriage return as character
/// references (a parser would otherwise read them back as spaces); a character that XML 1.0
/// cannot carry at all (the other C0 controls, U+FFFE, U+FFFF) as U+FFFD, so that the document
/// stays well-formed whatever `s` is (a validated robot name has none of the last two kinds).
pub(super) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\u{0}'..='\u{1f}' | '\u{fffe}' | '\u{ffff}' => out.push('\u{fffd}'),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::escape;

    #[test]
    fn escaped_text_is_a_well_formed_attribute_and_reads_back() {
        // Every ASCII character, the two XML cannot carry above it, and some that it can.
        let mut s: String = (0u8..=0x7f).map(char::from).collect();
        s.push_str("\u{85}\u{fffe}\u{ffff}\u{fffd}日本 🤖");
        let xml = format!("<a v=\"{}\">{}</a>", escape(&s), escape(&s));
        let doc = roxmltree::Document::parse(&xml).expect("well-formed");
        let expected: String = s
            .chars()
            .map(|c| match c {
                '\t' | '\n' | '\r' => c,
                '\u{0}'..='\u{1f}' | '\u{fffe}' | '\u{ffff}' => '\u{fffd}',
                c => c,
            })
            .collect();
        assert_eq!(doc.root_element().attribute("v"), Some(expected.as_str()));
        // Element text: a parser normalises a literal CR (here a reference) the same way.
        assert_eq!(doc.root_element().text(), Some(expected.as_str()));
    }
}
