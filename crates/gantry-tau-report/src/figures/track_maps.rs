//! The figures of the adequacy test and the track maps (`gantry-tau calibrate --model general
//! [--track-maps]`): the residuals' bin means against each cart position, per axis; the maps
//! with their 2σ bands.

use gantry_tau::calibration::track_maps::{Adequacy, TrackMapFit};

use crate::{Figure, LineStyle, Marker, Panel, Series};

/// Colours of the x, y, z components.
const AXES: [(&str, (u8, u8, u8)); 3] = [
    ("x", (200, 60, 40)),
    ("y", (40, 140, 70)),
    ("z", (40, 90, 200)),
];
/// Colour of a map and of its band.
const MAP: (u8, u8, u8) = (20, 20, 20);
const BAND: (u8, u8, u8) = (120, 120, 200);

/// The residuals' bin means (µm, measurement frame) against each track's cart position: one
/// panel per track, one series per axis. A bent track shows as a smooth curve along its own
/// cart's position; noise as scatter about zero within the noise of a bin mean.
#[must_use]
pub fn residual_pattern(adequacy: &Adequacy, what: &str) -> Figure {
    let panels = adequacy
        .tracks
        .iter()
        .map(|t| {
            let series = AXES
                .iter()
                .enumerate()
                .map(|(a, (name, color))| {
                    Series::new(
                        format!("mean residual {name}"),
                        t.bins.iter().map(|b| (b.q, b.mean[a] * 1e6)).collect(),
                        LineStyle::Solid,
                    )
                    .with_marker(Marker::Dot)
                    .with_color(*color)
                    .with_width(2)
                })
                .collect();
            Panel {
                title: format!(
                    "track {}: bin means {:.1}× their noise{}",
                    t.track,
                    (t.statistic / t.dof.max(1) as f64).sqrt(),
                    if t.systematic { ", systematic" } else { "" }
                ),
                x_label: format!("q{} [m]", t.track),
                y_label: "residual [µm]".into(),
                series,
                equal_aspect: false,
            }
        })
        .collect();
    Figure::new(
        format!(
            "residuals along the tracks, {what}: σ̂/σ = {:.2} (p = {:.1e})",
            adequacy.ratio, adequacy.p_value
        ),
        panels,
    )
}

/// The fitted maps (µm, robot frame, without their gauge part) with their 2σ bands: a grid of
/// tracks (rows) by components (columns).
#[must_use]
pub fn map_bands(fit: &TrackMapFit) -> Figure {
    let panels: Vec<Panel> = fit
        .bands
        .iter()
        .map(|b| {
            let at = |k: f64| -> Vec<(f64, f64)> {
                b.q.iter()
                    .zip(b.value.iter().zip(&b.sigma))
                    .map(|(q, (v, s))| (*q, (v + k * s) * 1e6))
                    .collect()
            };
            Panel {
                title: format!("track {} {}", b.track, b.component),
                x_label: format!("q{} [m]", b.track),
                y_label: "map [µm]".into(),
                series: vec![
                    Series::new("map", at(0.0), LineStyle::Solid)
                        .with_color(MAP)
                        .with_width(2),
                    Series::new("±2σ", at(2.0), LineStyle::Dashed).with_color(BAND),
                    Series::new("", at(-2.0), LineStyle::Dashed).with_color(BAND),
                ],
                equal_aspect: false,
            }
        })
        .collect();
    let rows = panels.len().div_ceil(3) as u32;
    let mut figure = Figure::new(
        format!(
            "track error maps ({} knots per map) with their 2σ bands",
            fit.knots
        ),
        panels,
    );
    figure.columns = 3;
    figure.width = 1500;
    figure.height = 300 * rows.max(1) + 60;
    figure
}
