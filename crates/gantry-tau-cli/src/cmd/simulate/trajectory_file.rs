//! `simulate --trajectory-file F.csv`: TCP samples (`t,x,y,z`, optional `vx,vy,vz`,
//! `ax,ay,az`) or cart samples (`t,q1,q2,q3`, optional `qd1,qd2,qd3`, `qdd1,qdd2,qdd3`), read
//! with the line and column of every bad cell in its error; `#` starts a comment line.

use std::path::Path;

use anyhow::{Context, Result, bail};
use gantry_tau::math::Vec3;
use gantry_tau::simulation::SampledData;
use gantry_tau::simulation::sampled::MAX_KNOTS;

use crate::common::{MAX_CSV_BYTES, MAX_LINE_BYTES, read_text};

/// Which space the samples are in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Space {
    /// TCP position, robot (world) frame, m.
    Tcp,
    /// Cart positions along the tracks, m.
    Carts,
}

/// The column groups of each space: position, velocity, acceleration.
const TCP: [[&str; 3]; 3] = [["x", "y", "z"], ["vx", "vy", "vz"], ["ax", "ay", "az"]];
const CARTS: [[&str; 3]; 3] = [
    ["q1", "q2", "q3"],
    ["qd1", "qd2", "qd3"],
    ["qdd1", "qdd2", "qdd3"],
];

/// The trimmed fields of one line.
fn split(line: &str) -> Vec<&str> {
    line.split(',').map(str::trim).collect()
}

/// Index of each name of `group` in `header`: all three, none, or an error naming the missing.
fn group(header: &[String], names: [&str; 3]) -> Result<Option<[usize; 3]>> {
    let found = names.map(|n| header.iter().position(|h| h == n));
    match found {
        [Some(a), Some(b), Some(c)] => Ok(Some([a, b, c])),
        [None, None, None] => Ok(None),
        _ => {
            let missing: Vec<&str> = names
                .iter()
                .zip(found)
                .filter(|(_, f)| f.is_none())
                .map(|(n, _)| *n)
                .collect();
            bail!(
                "columns {} come together: missing `{}`",
                names.join(","),
                missing.join("`, `")
            )
        }
    }
}

/// Reads the trajectory file at `path`: the space and the samples (times as in the file).
pub fn read(path: &Path) -> Result<(Space, SampledData)> {
    let name = path.display();
    let text = read_text(path, MAX_CSV_BYTES, MAX_LINE_BYTES)?;
    // Numeric CSV without quoting: split by hand to keep the real line numbers (1-based) of
    // every row across comment (`#`) and blank lines.
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let header: Vec<String> = lines
        .next()
        .map(|(_, l)| split(l).into_iter().map(str::to_owned).collect())
        .with_context(|| format!("{name}: no header line"))?;
    for (i, h) in header.iter().enumerate() {
        if header[..i].contains(h) {
            bail!("{name}: duplicate column `{h}`");
        }
        let known = h == "t" || TCP.iter().chain(&CARTS).any(|g| g.contains(&h.as_str()));
        if !known {
            bail!(
                "{name}: unknown column `{h}` (expected t,x,y,z[,vx,vy,vz[,ax,ay,az]] or \
                 t,q1,q2,q3[,qd1,qd2,qd3[,qdd1,qdd2,qdd3]])"
            );
        }
    }
    let t_col = header
        .iter()
        .position(|h| h == "t")
        .with_context(|| format!("{name}: missing column `t`"))?;
    let tcp = group(&header, TCP[0]).with_context(|| name.to_string())?;
    let carts = group(&header, CARTS[0]).with_context(|| name.to_string())?;
    let (space, names) = match (tcp, carts) {
        (Some(_), None) => (Space::Tcp, TCP),
        (None, Some(_)) => (Space::Carts, CARTS),
        (Some(_), Some(_)) => bail!("{name}: both TCP (x,y,z) and cart (q1,q2,q3) columns"),
        (None, None) => bail!("{name}: needs columns x,y,z (TCP) or q1,q2,q3 (carts)"),
    };
    let other = if space == Space::Tcp { CARTS } else { TCP };
    if let Some(h) = header
        .iter()
        .find(|h| other.iter().any(|g| g.contains(&h.as_str())))
    {
        bail!(
            "{name}: column `{h}` does not belong with {}",
            names[0].join(",")
        );
    }
    let cols: Vec<Option<[usize; 3]>> = names
        .iter()
        .map(|g| group(&header, *g).with_context(|| name.to_string()))
        .collect::<Result<_>>()?;
    if cols[2].is_some() && cols[1].is_none() {
        bail!(
            "{name}: accelerations ({}) need velocities ({}) too",
            names[2].join(","),
            names[1].join(",")
        );
    }
    let mut t = Vec::new();
    let mut values: [Vec<Vec3>; 3] = Default::default();
    for (line, l) in lines {
        let rec = split(l);
        if rec.len() != header.len() {
            bail!(
                "{name}: line {line}: {} fields, the header has {}",
                rec.len(),
                header.len()
            );
        }
        if t.len() == MAX_KNOTS {
            bail!("{name}: more than {MAX_KNOTS} samples (line {line})");
        }
        let cell = |c: usize| -> Result<f64> {
            let s = rec[c];
            let v: f64 = s.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{name}: line {line}, column `{}`: `{s}` is not a number",
                    header[c]
                )
            })?;
            if !v.is_finite() {
                bail!(
                    "{name}: line {line}, column `{}`: `{s}` is not finite",
                    header[c]
                );
            }
            Ok(v)
        };
        let tk = cell(t_col)?;
        if let Some(&prev) = t.last()
            && !(tk > prev)
        {
            bail!(
                "{name}: line {line}, column `t`: times must increase strictly \
                 ({tk} s after {prev} s)"
            );
        }
        t.push(tk);
        for (g, c) in cols.iter().enumerate() {
            if let Some([a, b, c]) = c {
                values[g].push(Vec3::new(cell(*a)?, cell(*b)?, cell(*c)?));
            }
        }
    }
    if t.len() < 2 {
        bail!("{name}: needs at least 2 samples (got {})", t.len());
    }
    let [position, velocity, acceleration] = values;
    Ok((
        space,
        SampledData {
            t,
            position,
            velocity: cols[1].map(|_| velocity),
            acceleration: cols[2].map(|_| acceleration),
        },
    ))
}
