//! The figures of a plan (`gantry-tau plan`): the phase plane $\dot s(s)$ with the
//! maximum-velocity curve and the limit active at each node, and the forces against their
//! limits.

use gantry_tau::api::plan::Planned;
use gantry_tau::motion::topp::Limit;

use crate::{Figure, LineStyle, Marker, Panel, Series};

/// Colour of the maximum-velocity curve.
const MVC: (u8, u8, u8) = (150, 150, 150);
/// Colour of the plan.
const PLAN: (u8, u8, u8) = (20, 20, 20);
/// Colour of a force limit.
const LIMIT: (u8, u8, u8) = (200, 40, 40);

/// The family of a limit, for the markers of the phase plane.
fn family(limit: Limit) -> Option<(&'static str, Marker, (u8, u8, u8))> {
    match limit {
        Limit::Velocity(_) => Some(("velocity limit", Marker::Ring, (60, 120, 220))),
        Limit::Acceleration(_) => Some(("acceleration limit", Marker::Square, (40, 170, 90))),
        Limit::Force(_) => Some(("force limit", Marker::Dot, (220, 80, 40))),
        Limit::TcpSpeed => Some(("TCP speed limit", Marker::Cross, (150, 60, 180))),
        Limit::Reach => None,
    }
}

/// The phase plane: $\dot s$ of the plan (solid) and of the maximum-velocity curve (dashed)
/// against $s$, with a marker at each node whose motion a limit bounds (nodes without one are
/// bounded by what comes later: braking).
#[must_use]
pub fn phase_plane(planned: &Planned) -> Figure {
    let nodes = &planned.nodes;
    let mut series = vec![
        Series::new(
            "maximum-velocity curve",
            nodes.iter().map(|n| (n.s, n.sd_max)).collect(),
            LineStyle::Dashed,
        )
        .with_color(MVC)
        .with_width(2),
        Series::new(
            "plan",
            nodes.iter().map(|n| (n.s, n.sd)).collect(),
            LineStyle::Solid,
        )
        .with_color(PLAN)
        .with_width(2),
    ];
    let names = [
        "velocity limit",
        "acceleration limit",
        "force limit",
        "TCP speed limit",
    ];
    for name in names {
        let mut marker = None;
        let points: Vec<(f64, f64)> = nodes
            .iter()
            .filter_map(|n| {
                let f = family(n.active)?;
                (f.0 == name).then(|| {
                    marker = Some((f.1, f.2));
                    (n.s, n.sd)
                })
            })
            .collect();
        if let Some((m, c)) = marker {
            series.push(
                Series::new(name, points, LineStyle::Points)
                    .with_marker(m)
                    .with_color(c),
            );
        }
    }
    Figure::single(Panel {
        title: format!(
            "phase plane: {} in {:.4} s ({})",
            planned.path, planned.duration_s, planned.robot
        ),
        x_label: "s [m]".into(),
        y_label: "ds/dt [m/s]".into(),
        series,
        equal_aspect: false,
    })
}

/// The actuator force of each cart against time, with its limit (dashed, both signs).
#[must_use]
pub fn forces(planned: &Planned) -> Figure {
    let t_end = planned.duration_s;
    let step = (planned.trajectory.len() / 4000).max(1);
    let panels = (0..3)
        .map(|j| {
            let limit = planned.limits.force[j];
            let line = |v: f64| vec![(0.0, v), (t_end, v)];
            Panel {
                title: format!(
                    "cart {}: peak {:.1} N of {:.1} N",
                    j + 1,
                    planned.peak_force_n[j],
                    limit
                ),
                x_label: "t [s]".into(),
                y_label: "force [N]".into(),
                series: vec![
                    Series::new(
                        "force",
                        planned
                            .trajectory
                            .iter()
                            .step_by(step)
                            .map(|s| (s.t, s.tau[j]))
                            .collect(),
                        LineStyle::Solid,
                    )
                    .with_color(PLAN),
                    Series::new("limit", line(limit), LineStyle::Dashed).with_color(LIMIT),
                    Series::new("", line(-limit), LineStyle::Dashed).with_color(LIMIT),
                ],
                equal_aspect: false,
            }
        })
        .collect();
    Figure::new(
        format!(
            "actuator forces of the plan{}",
            if planned.friction.is_some() {
                " (friction included)"
            } else {
                ""
            }
        ),
        panels,
    )
}

/// Both figures with their file stems (`plan_phase`, `plan_forces`).
#[must_use]
pub fn plan_figures(planned: &Planned) -> [(Figure, &'static str); 2] {
    [
        (phase_plane(planned), "plan_phase"),
        (forces(planned), "plan_forces"),
    ]
}
