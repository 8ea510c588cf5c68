//! The CSV writer of measurements ([`to_csv`]).

use super::measurement::MeasurementSet;

/// Writes a measurement set as CSV text (`q1,q2,q3,x,y,z`, plus `weight` when any weight is not
/// 1 and `rx,ry,rz` when every measurement has an orientation). Numbers are written in Rust's
/// shortest round-trip form, so [`parse_csv`](super::parse_csv) reads back exactly the same values.
#[must_use]
pub fn to_csv(set: &MeasurementSet) -> String {
    use std::fmt::Write;
    let ms = &set.measurements;
    let weights = ms.iter().any(|m| m.weight != 1.0);
    let orient = !ms.is_empty() && ms.iter().all(|m| m.orientation.is_some());
    let mut s = String::from("q1,q2,q3,x,y,z");
    if weights {
        s.push_str(",weight");
    }
    if orient {
        s.push_str(",rx,ry,rz");
    }
    s.push('\n');
    for m in ms {
        let _ = write!(
            s,
            "{},{},{},{},{},{}",
            m.q.x, m.q.y, m.q.z, m.tcp.x, m.tcp.y, m.tcp.z
        );
        if weights {
            let _ = write!(s, ",{}", m.weight);
        }
        if let (true, Some(r)) = (orient, m.orientation) {
            let _ = write!(s, ",{},{},{}", r.x, r.y, r.z);
        }
        s.push('\n');
    }
    s
}
