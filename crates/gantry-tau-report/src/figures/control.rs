//! [Dressler2007, Figs. 7–8] and the TCP error, from the time series of a simulation log.

use gantry_tau::simulation::{LogSample, SimulationLog};

use crate::{Figure, LineStyle, Panel, Series};

/// Colour of the reference in Fig. 7 (drawn on top of the actual position).
const REFERENCE: (u8, u8, u8) = (20, 20, 20);
/// Colour of the actual position in Fig. 7.
const ACTUAL: (u8, u8, u8) = (90, 160, 230);

/// Most points drawn per series: longer logs are thinned to every `n / 4000`-th sample.
const MAX_POINTS: usize = 4000;

/// Every `step`-th sample of `f` against time, `step = max(1, samples / 4000)`.
fn series(
    log: &SimulationLog,
    name: &str,
    style: LineStyle,
    f: impl Fn(&LogSample) -> f64,
) -> Series {
    let step = (log.samples.len() / MAX_POINTS).max(1);
    let points = log
        .samples
        .iter()
        .step_by(step)
        .map(|s| (s.t, f(s)))
        .collect();
    Series::new(name, points, style)
}

/// Length of the start-up window that Fig. 7's first error panel shows, s.
const STARTUP: f64 = 1.0;

/// The tracking errors $q_{\text{ref}} - q$ of the three carts in mm over `samples` (thinned
/// to at most 4000 points each).
fn error_panel(title: &str, samples: &[LogSample]) -> Panel {
    let step = (samples.len() / MAX_POINTS).max(1);
    Panel {
        title: title.into(),
        x_label: "t [s]".into(),
        y_label: "q_ref - q [mm]".into(),
        series: (0..3)
            .map(|i| {
                let points = samples
                    .iter()
                    .step_by(step)
                    .map(|s| (s.t, (s.q_ref[i] - s.q[i]) * 1e3))
                    .collect();
                Series::new(format!("cart {}", i + 1), points, LineStyle::Solid).with_width(1)
            })
            .collect(),
        equal_aspect: false,
    }
}

/// One panel per cart against time, with the series `make(i)` of cart `i`.
fn cart_panels(y_label: &str, make: &dyn Fn(usize) -> Vec<Series>) -> Vec<Panel> {
    (0..3)
        .map(|i| Panel {
            title: format!("cart {}", i + 1),
            x_label: "t [s]".into(),
            y_label: y_label.into(),
            series: make(i),
            equal_aspect: false,
        })
        .collect()
}

/// The three figures of a run with their file stems: Fig. 7 (reference vs actual cart
/// positions $q_{\text{ref}}, q$ in m, the reference dashed on top of the actual, then the
/// tracking errors $q_{\text{ref}} - q$ of the three carts in mm over the first second, where
/// the start-up transient can be read, and after it), Fig. 8 (feedforward vs PID force per cart in N), and the
/// TCP tracking error over time in mm. `label` is appended to the titles in parentheses
/// (e.g. the feedforward model; nothing when empty).
#[must_use]
pub fn control_figures(log: &SimulationLog, label: &str) -> [(Figure, &'static str); 3] {
    let suffix = if label.is_empty() {
        String::new()
    } else {
        format!(" ({label})")
    };
    let mut panels = cart_panels("q [m]", &|i| {
        vec![
            series(log, "actual", LineStyle::Solid, |s| s.q[i])
                .with_color(ACTUAL)
                .with_width(3),
            series(log, "reference", LineStyle::Dashed, |s| s.q_ref[i])
                .with_color(REFERENCE)
                .with_width(1),
        ]
    });
    let t0 = log.samples.first().map_or(0.0, |s| s.t);
    let end = t0 + STARTUP;
    panels.push(error_panel(
        &format!("tracking error, start-up (first {STARTUP} s)"),
        &log.samples[..log.samples.partition_point(|s| s.t <= end)],
    ));
    panels.push(error_panel(
        &format!("tracking error after the start-up (t > {STARTUP} s)"),
        &log.samples[log.samples.partition_point(|s| s.t <= end)..],
    ));
    let fig7 = Figure::new(
        format!("Fig. 7: reference (dashed) and actual (solid) cart positions{suffix}"),
        panels,
    );
    let fig8 = Figure::new(
        format!("Fig. 8: feedforward (solid) and PID (dashed) force per cart{suffix}"),
        cart_panels("force [N]", &|i| {
            vec![
                series(log, "feedforward", LineStyle::Solid, |s| s.tau_ff[i]),
                series(log, "PID", LineStyle::Dashed, |s| s.tau_pid[i]),
            ]
        }),
    );
    let tcp = Figure::single(Panel {
        title: format!("TCP tracking error |x_ref - x|{suffix}"),
        x_label: "t [s]".into(),
        y_label: "error [mm]".into(),
        series: vec![series(log, "TCP error", LineStyle::Solid, |s| {
            s.tcp_error * 1e3
        })],
        equal_aspect: false,
    });
    [
        (fig7, "fig7_cart_positions"),
        (fig8, "fig8_forces"),
        (tcp, "tcp_error"),
    ]
}
