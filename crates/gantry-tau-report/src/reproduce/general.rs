//! Section 3 of the `reproduce` report (beyond the paper): the general model calibrated on a
//! robot whose link clusters are not parallelograms.

use std::fmt::Write as _;

use gantry_tau::api::reproduce::GeneralSection;

/// Section 3: the true robot, the calibration, the errors against the truth and the
/// measurements, the figure.
pub(super) fn section(s: &GeneralSection) -> String {
    let mut out = String::new();
    let um = |x: f64| format!("{:.2}", x * 1e6);
    let _ = writeln!(
        out,
        "\n\n## 3. Beyond the paper: calibrating the general model\n\n\
         True robot: as in step 1 with every link's length off by another 0.3 mm and every cart- \
         and plate-side joint by 0.3 mm (per link and axis), so no link cluster is a parallelogram and the plate tilts — no per-chain model can represent it. \
         The general model's 69 parameters (every link length and joint, every track, the \
         tracker frame) are calibrated from the non-parallel calibration ({} poses; {} \
         validate); the TCP positions identify {} combinations of them, named in \
         `general/report_general.txt` (`docs/calibration.md`, 4a).\n\n\
         | model | error against the noise-free truth, µm | validation mean, µm |\n\
         |---|---|---|\n\
         | non-parallel | {} | {} |\n\
         | general | {} ({:.2}×) | {} |\n\
         | true robot (noise floor) | 0 | {} |\n\n\
         ![general model](general/validation_errors.png)",
        s.calibration_poses,
        s.validation_poses,
        s.rank,
        um(s.truth_error_nonparallel),
        um(s.nonparallel.mean),
        um(s.truth_error_general),
        s.truth_error_ratio,
        um(s.general.mean),
        um(s.noise_floor.mean),
    );
    out
}
