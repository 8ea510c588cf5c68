//! The fitted firmware parameters as configuration text: a Klipper `[printer] kinematics:
//! delta` section with its `[stepper_a|b|c]` values, and RepRapFirmware `M665`/`M666` lines.
//! Millimetres and degrees with 9 decimals, so that the text holds the fit to far below 1 nm
//! (the firmware reads the values as written).

use super::firmware::DEFAULT_ANGLES_DEG;
use super::project::FirmwareFit;

fn mm(v: f64) -> String {
    format!("{:.9}", v * 1e3)
}

fn header(fit: &FirmwareFit, robot: &str, comment: &str, firmware: &str) -> String {
    let mut s = format!(
        "{comment} Linear delta parameters for {firmware}, fitted by gantry-tau to the robot \"{robot}\".\n\
         {comment} Units: mm and degrees. Position error left by this model over the {} fit points:\n\
         {comment}   RMS {:.4} mm, max {:.4} mm.\n",
        fit.points,
        fit.rms_m * 1e3,
        fit.max_m * 1e3
    );
    let lines = fit.unheld.lines();
    if lines.is_empty() {
        s.push_str(&format!(
            "{comment} The firmware's model holds every feature of this robot.\n"
        ));
    } else {
        s.push_str(&format!(
            "{comment} Not held by the firmware's delta model:\n"
        ));
        for l in lines {
            s.push_str(&format!("{comment}   {l}\n"));
        }
    }
    s
}

/// Klipper's configuration: `[printer]` with `kinematics: delta` and `delta_radius`, and per
/// tower `[stepper_a|b|c]` with `angle`, `arm_length` and `position_endstop` (the values
/// `DELTA_CALIBRATE` saves; merge them into `printer.cfg`).
#[must_use]
pub fn klipper_config(fit: &FirmwareFit, robot: &str) -> String {
    let f = &fit.firmware;
    let mut s = header(fit, robot, "#", "Klipper");
    s.push_str(&format!(
        "[printer]\nkinematics: delta\ndelta_radius: {}\n",
        mm(f.radius_m)
    ));
    for (i, axis) in ["a", "b", "c"].iter().enumerate() {
        s.push_str(&format!(
            "\n[stepper_{axis}]\nangle: {:.9}\narm_length: {}\nposition_endstop: {}\n",
            f.angles_deg[i],
            mm(f.arms_m[i]),
            mm(f.endstops_m[i])
        ));
    }
    s
}

/// RepRapFirmware's `M665 L… R… H… X… Y… Z…` (diagonals per tower, delta radius, homed height,
/// tower angle corrections from 210°, 330°, 90°) and `M666 X… Y… Z… A0 B0` (endstop adjustments,
/// summing to zero as RRF keeps them; no bed tilt), for `config.g` or `config-override.g`.
#[must_use]
pub fn rrf_config(fit: &FirmwareFit, robot: &str) -> String {
    let f = &fit.firmware;
    let homed = f.endstops_m.iter().sum::<f64>() / 3.0;
    let mut s = header(fit, robot, ";", "RepRapFirmware");
    let corr: [f64; 3] = std::array::from_fn(|i| f.angles_deg[i] - DEFAULT_ANGLES_DEG[i]);
    s.push_str(&format!(
        "M665 L{}:{}:{} R{} H{} X{:.9} Y{:.9} Z{:.9}\n",
        mm(f.arms_m[0]),
        mm(f.arms_m[1]),
        mm(f.arms_m[2]),
        mm(f.radius_m),
        mm(homed),
        corr[0],
        corr[1],
        corr[2]
    ));
    s.push_str(&format!(
        "M666 X{} Y{} Z{} A0 B0\n",
        mm(f.endstops_m[0] - homed),
        mm(f.endstops_m[1] - homed),
        mm(f.endstops_m[2] - homed)
    ));
    s
}
