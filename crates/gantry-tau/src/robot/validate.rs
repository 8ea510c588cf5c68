//! Field-by-field validation of a [`RobotParams`], with errors that name the field.

use super::params::RobotParams;
use crate::error::ModelError;

fn finite(field: &str, values: &[f64]) -> Result<(), ModelError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) if values.len() > 1 => Err(ModelError::invalid(
            format!("{field}[{i}]"),
            format!("must be finite (got {})", values[i]),
        )),
        Some(_) => Err(ModelError::invalid(
            field,
            format!("must be finite (got {})", values[0]),
        )),
        None => Ok(()),
    }
}

fn positive(field: &str, v: f64) -> Result<(), ModelError> {
    finite(field, &[v])?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ModelError::invalid(field, format!("must be > 0 (got {v})")))
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), ModelError> {
    finite(field, &[v])?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(ModelError::invalid(
            field,
            format!("must be >= 0 (got {v})"),
        ))
    }
}

/// Checks every field of `p`; the first problem found is returned.
pub(super) fn validate(p: &RobotParams) -> Result<(), ModelError> {
    finite("gravity", &p.gravity)?;
    if p.tracks.len() != 3 {
        return Err(ModelError::invalid(
            "tracks",
            format!("must have exactly 3 entries (got {})", p.tracks.len()),
        ));
    }
    for (i, t) in p.tracks.iter().enumerate() {
        let f = |name: &str| format!("tracks[{i}].{name}");
        finite(&f("origin"), &t.origin)?;
        finite(&f("direction"), &t.direction)?;
        let n = t.direction.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n < 1e-9 {
            return Err(ModelError::invalid(f("direction"), "must not be zero"));
        }
        positive(&f("scale"), t.scale)?;
        finite(&f("stroke"), &t.stroke)?;
        if t.stroke[0] >= t.stroke[1] {
            return Err(ModelError::invalid(
                f("stroke"),
                format!("must be [min, max] with min < max (got {:?})", t.stroke),
            ));
        }
        non_negative(&f("cart_mass"), t.cart_mass)?;
    }
    if p.links.len() != 6 {
        return Err(ModelError::invalid(
            "links",
            format!("must have exactly 6 entries (got {})", p.links.len()),
        ));
    }
    let mut count = [0usize; 3];
    for (k, l) in p.links.iter().enumerate() {
        let f = |name: &str| format!("links[{k}].{name}");
        if !(1..=3).contains(&l.chain) {
            return Err(ModelError::invalid(
                f("chain"),
                format!("must be 1, 2 or 3 (got {})", l.chain),
            ));
        }
        count[l.chain - 1] += 1;
        finite(&f("cart_joint"), &l.cart_joint)?;
        finite(&f("plate_joint"), &l.plate_joint)?;
        positive(&f("length"), l.length)?;
        non_negative(&f("mass"), l.mass)?;
    }
    for (i, &n) in count.iter().enumerate() {
        if n != i + 1 {
            return Err(ModelError::invalid(
                "links",
                format!(
                    "must form a 3-2-1 layout: chain {} needs {} link(s), found {n}",
                    i + 1,
                    i + 1
                ),
            ));
        }
    }
    non_negative("plate.mass", p.plate.mass)?;
    finite("plate.com", &p.plate.com)?;
    finite("plate.tcp", &p.plate.tcp)?;
    if let Some(inertia) = &p.plate.inertia {
        validate_inertia(inertia)?;
    }
    Ok(())
}

fn validate_inertia(i: &[[f64; 3]; 3]) -> Result<(), ModelError> {
    for (r, row) in i.iter().enumerate() {
        finite(&format!("plate.inertia[{r}]"), row)?;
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
