//! The CSV files of `plan --out`.

use std::fmt::Write;

use crate::motion::plan::{NodeOut, Sample};

/// `trajectory.csv`: `t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3` (s, m, m/s, m/s²), the columns
/// `simulate --trajectory-file` reads.
#[must_use]
pub fn trajectory(samples: &[Sample]) -> String {
    let mut out = String::with_capacity(samples.len() * 200);
    out.push_str("t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3\n");
    for s in samples {
        let _ = write!(out, "{}", s.t);
        for v in [&s.q, &s.qd, &s.qdd] {
            for c in v.iter() {
                let _ = write!(out, ",{c}");
            }
        }
        out.push('\n');
    }
    out
}

/// `forces.csv`: `t,s,sd,tau1,tau2,tau3,tcp_speed` (s, m, m/s, N, m/s).
#[must_use]
pub fn forces(samples: &[Sample]) -> String {
    let mut out = String::with_capacity(samples.len() * 120);
    out.push_str("t,s,sd,tau1,tau2,tau3,tcp_speed\n");
    for s in samples {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{}",
            s.t, s.s, s.sd, s.tau.x, s.tau.y, s.tau.z, s.tcp_speed
        );
    }
    out
}

/// `phase.csv`: `s,sd,sd_max,active` (m, m/s, m/s, the limit that bounds the motion).
#[must_use]
pub fn phase(nodes: &[NodeOut]) -> String {
    let mut out = String::with_capacity(nodes.len() * 60);
    out.push_str("s,sd,sd_max,active\n");
    for n in nodes {
        let _ = writeln!(out, "{},{},{},{}", n.s, n.sd, n.sd_max, n.active.name());
    }
    out
}
