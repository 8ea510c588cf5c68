//! Field-by-field validation of a [`RobotParams`], with errors that name the field.
//!
//! Besides finiteness and signs, every magnitude is bounded so that what the models derive
//! from a valid robot (norms, unit vectors, track vectors $c_i = s_i u_i$, cart positions
//! $o_i + c_i q_i$ within the stroke, squared link vectors, masses times accelerations) is finite
//! everywhere in the workspace. The bounds are far beyond any real Gantry-Tau and are
//! documented in `docs/robot-file.md`.

use super::params::RobotParams;
use crate::error::ModelError;
use std::fmt::Display;

use crate::math::Vec3;

/// Largest magnitude of a coordinate, m: each component of a track origin, a joint position,
/// the plate's centre of mass and TCP, a stroke limit, and of a track direction.
pub const MAX_COORDINATE: f64 = 1e6;
/// Smallest link length $L_k$, m.
pub const MIN_LENGTH: f64 = 1e-6;
/// Largest link length $L_k$, m.
pub const MAX_LENGTH: f64 = 1e6;
/// Smallest track scale $s_i = |c_i|$ (m of travel per unit of $q_i$).
pub const MIN_TRACK_SCALE: f64 = 1e-12;
/// Largest track scale $s_i = |c_i|$.
pub const MAX_TRACK_SCALE: f64 = 1e6;
/// Largest mass of a cart, a link or the plate, kg.
pub const MAX_MASS: f64 = 1e9;
/// Largest magnitude of a plate inertia entry, kg m².
pub const MAX_INERTIA: f64 = 1e12;
/// Largest norm of the gravity vector, m s⁻².
pub const MAX_GRAVITY: f64 = 1e3;

fn finite(field: impl Display + Copy, values: &[f64]) -> Result<(), ModelError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) if values.len() > 1 => Err(ModelError::invalid(
            format!("{field}[{i}]"),
            format!("must be finite (got {})", values[i]),
        )),
        Some(_) => Err(ModelError::invalid(
            field.to_string(),
            format!("must be finite (got {})", values[0]),
        )),
        None => Ok(()),
    }
}

/// Field names are formatted only for an error (pass `format_args!(…)` for a composed name).
///
/// Finite, and every component at most `max` in magnitude; the error names the component
/// (`field[i]`).
pub(super) fn bounded(
    field: impl Display + Copy,
    values: &[f64],
    max: f64,
) -> Result<(), ModelError> {
    finite(field, values)?;
    match values.iter().position(|v| v.abs() > max) {
        Some(i) if values.len() > 1 => Err(too_large(format_args!("{field}[{i}]"), values[i], max)),
        Some(_) => Err(too_large(field, values[0], max)),
        None => Ok(()),
    }
}

/// As [`bounded`], but the error names the whole `field`.
pub(super) fn bounded_vector(
    field: impl Display + Copy,
    values: &[f64],
    max: f64,
) -> Result<(), ModelError> {
    match values.iter().find(|v| !(v.abs() <= max)) {
        Some(v) if !v.is_finite() => Err(ModelError::invalid(
            field.to_string(),
            format!("must be finite (got {v})"),
        )),
        Some(&v) => Err(too_large(field, v, max)),
        None => Ok(()),
    }
}

fn too_large(field: impl Display + Copy, v: f64, max: f64) -> ModelError {
    ModelError::invalid(
        field.to_string(),
        format!("must be at most {max:e} in magnitude (got {v:e})"),
    )
}

/// Finite and in `[min, max]` (`min > 0`).
pub(super) fn in_range(
    field: impl Display + Copy,
    v: f64,
    min: f64,
    max: f64,
) -> Result<(), ModelError> {
    finite(field, &[v])?;
    if !(v > 0.0) {
        return Err(ModelError::invalid(
            field.to_string(),
            format!("must be > 0 (got {v})"),
        ));
    }
    if v < min || v > max {
        return Err(ModelError::invalid(
            field.to_string(),
            format!("must be in [{min:e}, {max:e}] (got {v:e})"),
        ));
    }
    Ok(())
}

/// Finite and in `[0, max]`.
pub(super) fn mass(field: impl Display + Copy, v: f64, max: f64) -> Result<(), ModelError> {
    finite(field, &[v])?;
    if !(v >= 0.0) {
        return Err(ModelError::invalid(
            field.to_string(),
            format!("must be >= 0 (got {v})"),
        ));
    }
    if v > max {
        return Err(ModelError::invalid(
            field.to_string(),
            format!("must be at most {max:e} kg (got {v:e})"),
        ));
    }
    Ok(())
}

/// Gravity: finite, with a norm of at most [`MAX_GRAVITY`].
pub(super) fn gravity(field: impl Display + Copy, g: &[f64; 3]) -> Result<(), ModelError> {
    bounded(field, g, MAX_GRAVITY)?;
    let n = Vec3::from(*g).norm();
    if n > MAX_GRAVITY {
        return Err(ModelError::invalid(
            field.to_string(),
            format!("must have a norm of at most {MAX_GRAVITY:e} m/s² (got {n:e})"),
        ));
    }
    Ok(())
}

/// The unit track direction $u = \tilde u/|\tilde u|$ of a finite, bounded, non-zero
/// `direction`, normalised without under- or overflow: the vector is first divided by its
/// largest component magnitude (exact for a direction along an axis, however small).
///
/// # Errors
/// [`ModelError::Invalid`] naming `field` for a non-finite, too large or zero direction.
pub(super) fn unit_direction(field: &str, direction: &[f64; 3]) -> Result<Vec3, ModelError> {
    bounded(field, direction, MAX_COORDINATE)?;
    let largest = direction.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if !(largest > 0.0) {
        return Err(ModelError::invalid(field, "must not be zero"));
    }
    let scaled = Vec3::from(*direction) / largest;
    let n = scaled.norm();
    let unit = scaled / n;
    if !(n.is_finite() && n >= 1.0 && unit.iter().all(|v| v.is_finite())) {
        return Err(ModelError::invalid(
            field,
            format!("cannot be normalised (got {direction:?})"),
        ));
    }
    Ok(unit)
}

/// Whether `c` is a Unicode noncharacter: U+FDD0–U+FDEF and the last two code points of every
/// plane (U+FFFE, U+FFFF, U+1FFFE, …).
fn is_noncharacter(c: char) -> bool {
    let u = u32::from(c);
    (0xFDD0..=0xFDEF).contains(&u) || u & 0xFFFE == 0xFFFE
}

/// The robot's `name`: text that every format the robot is written in can carry as it is (TOML,
/// XML attributes of the MJCF and URDF exports, JSON): no control character (U+0000–U+001F,
/// U+007F–U+009F: tab, newline, …) and no Unicode noncharacter (U+FDD0–U+FDEF, U+FFFE, U+FFFF
/// and their equivalents in the other planes). Everything else, spaces, quotes, `<`, `&` and
/// any script, is allowed (the exporters escape it).
///
/// # Errors
/// [`ModelError::Invalid`] naming `name` and the first character that is not allowed.
pub(super) fn name(name: &str) -> Result<(), ModelError> {
    match name
        .char_indices()
        .find(|&(_, c)| c.is_control() || is_noncharacter(c))
    {
        Some((at, c)) => Err(ModelError::invalid(
            "name",
            format!(
                "must not contain control characters or Unicode noncharacters \
                 (got U+{:04X} at byte {at}); letters, digits, spaces and punctuation are allowed",
                u32::from(c)
            ),
        )),
        None => Ok(()),
    }
}

/// Checks every field of `p`; the first problem found is returned.
pub(super) fn validate(p: &RobotParams) -> Result<(), ModelError> {
    name(&p.name)?;
    gravity("gravity", &p.gravity)?;
    if p.tracks.len() != 3 {
        return Err(ModelError::invalid(
            "tracks",
            format!("must have exactly 3 entries (got {})", p.tracks.len()),
        ));
    }
    for (i, t) in p.tracks.iter().enumerate() {
        let f = |name: &str| format!("tracks[{i}].{name}");
        bounded(&f("origin"), &t.origin, MAX_COORDINATE)?;
        unit_direction(&f("direction"), &t.direction)?;
        in_range(&f("scale"), t.scale, MIN_TRACK_SCALE, MAX_TRACK_SCALE)?;
        bounded(&f("stroke"), &t.stroke, MAX_COORDINATE)?;
        if t.stroke[0] >= t.stroke[1] {
            return Err(ModelError::invalid(
                f("stroke"),
                format!("must be [min, max] with min < max (got {:?})", t.stroke),
            ));
        }
        mass(&f("cart_mass"), t.cart_mass, MAX_MASS)?;
    }
    if p.links.len() != 6 {
        return Err(ModelError::invalid(
            "links",
            format!("must have exactly 6 entries (got {})", p.links.len()),
        ));
    }
    for (k, l) in p.links.iter().enumerate() {
        let f = |name: &str| format!("links[{k}].{name}");
        if !(1..=3).contains(&l.chain) {
            return Err(ModelError::invalid(
                f("chain"),
                format!("must be 1, 2 or 3 (got {})", l.chain),
            ));
        }
        bounded(&f("cart_joint"), &l.cart_joint, MAX_COORDINATE)?;
        bounded(&f("plate_joint"), &l.plate_joint, MAX_COORDINATE)?;
        in_range(&f("length"), l.length, MIN_LENGTH, MAX_LENGTH)?;
        mass(&f("mass"), l.mass, MAX_MASS)?;
    }
    mass("plate.mass", p.plate.mass, MAX_MASS)?;
    bounded("plate.com", &p.plate.com, MAX_COORDINATE)?;
    bounded("plate.tcp", &p.plate.tcp, MAX_COORDINATE)?;
    if let Some(inertia) = &p.plate.inertia {
        validate_inertia(inertia)?;
    }
    if let Some(f) = &p.friction {
        validate_friction(f)?;
    }
    Ok(())
}

/// Largest friction coefficient or force offset, N (or N s m⁻¹).
pub const MAX_FRICTION: f64 = 1e9;

fn validate_friction(f: &super::params::FrictionParams) -> Result<(), ModelError> {
    for (field, values) in [
        ("friction.viscous", &f.viscous),
        ("friction.coulomb", &f.coulomb),
    ] {
        bounded(field, values, MAX_FRICTION)?;
        if let Some(i) = values.iter().position(|v| *v < 0.0) {
            return Err(ModelError::invalid(
                format!("{field}[{i}]"),
                format!("must be >= 0 (got {})", values[i]),
            ));
        }
    }
    bounded("friction.offset", &f.offset, MAX_FRICTION)?;
    let v = f.smoothing_velocity;
    if !(v.is_finite() && v > 0.0 && v <= MAX_COORDINATE) {
        return Err(ModelError::invalid(
            "friction.smoothing_velocity",
            format!("must be in (0, {MAX_COORDINATE:e}] m/s (got {v})"),
        ));
    }
    Ok(())
}

fn validate_inertia(i: &[[f64; 3]; 3]) -> Result<(), ModelError> {
    for (r, row) in i.iter().enumerate() {
        bounded(&format!("plate.inertia[{r}]"), row, MAX_INERTIA)?;
    }
    let scale = i.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
    for r in 0..3 {
        for c in 0..r {
            if (i[r][c] - i[c][r]).abs() > 1e-9 * scale.max(1e-300) {
                return Err(ModelError::invalid(
                    format!("plate.inertia[{r}][{c}]"),
                    format!("must equal plate.inertia[{c}][{r}] (the tensor is symmetric)"),
                ));
            }
        }
    }
    let m = nalgebra::Matrix3::from_fn(|r, c| i[r][c]);
    let eig = m.symmetric_eigen().eigenvalues;
    let min = eig.min();
    if min < -1e-12 * scale.max(1e-300) {
        return Err(ModelError::invalid(
            "plate.inertia",
            format!("must be positive semi-definite (smallest eigenvalue {min:e})"),
        ));
    }
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    let tol = 1e-9 * scale;
    if a + b < c - tol || b + c < a - tol || a + c < b - tol {
        return Err(ModelError::invalid(
            "plate.inertia",
            "principal moments violate the triangle inequality (not a physical body)",
        ));
    }
    Ok(())
}
