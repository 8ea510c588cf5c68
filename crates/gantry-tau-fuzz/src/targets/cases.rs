//! The named cases of each target ([`cases`], [`TARGETS`]).

use super::ctx::Ctx;
use super::generate::{cal_input, csv_input, dyn_input, kin_input, robot_input, sim_input};
use super::input::Input;
use crate::mutate::TextMutation;
use rand::rngs::StdRng;

/// A named case of a target: how its inputs are generated.
pub struct Case {
    /// `target.case`.
    pub name: &'static str,
    pub(super) generate: fn(&Ctx, &mut StdRng) -> Input,
}

macro_rules! kin_case {
    ($name:literal, $op:literal, $extreme:literal) => {
        Case {
            name: $name,
            generate: |c, r| kin_input(c, r, $op, $extreme),
        }
    };
}

macro_rules! cal_case {
    ($name:literal, $op:literal, $mode:literal) => {
        Case {
            name: $name,
            generate: |c, r| cal_input(c, r, $op, $mode),
        }
    };
}

macro_rules! gen_cal_case {
    ($name:literal, $mode:literal) => {
        Case {
            name: $name,
            generate: |c, r| Input::GeneralCalibration(crate::more::gen_cal_input(c, r, $mode)),
        }
    };
}

macro_rules! design_case {
    ($name:literal, $op:literal, $mode:literal) => {
        Case {
            name: $name,
            generate: |c, r| Input::PoseDesign(crate::more::pose_design_input(c, r, $op, $mode)),
        }
    };
}

macro_rules! instrument_case {
    ($name:literal, $how:ident, $which:literal) => {
        Case {
            name: $name,
            generate: |c, r| {
                Input::Instruments(crate::more::instrument_input(
                    c,
                    r,
                    TextMutation::$how,
                    $which,
                ))
            },
        }
    };
}

macro_rules! plan_case {
    ($name:literal, $mode:literal) => {
        Case {
            name: $name,
            generate: |c, r| Input::Plan(crate::more::plan_input(c, r, $mode)),
        }
    };
}

macro_rules! ident_case {
    ($name:literal, $op:literal, $mode:literal) => {
        Case {
            name: $name,
            generate: |c, r| Input::Identification(crate::more::ident_input(c, r, $op, $mode)),
        }
    };
}

/// The cases of each target, by target name.
pub fn cases(target: &str) -> &'static [Case] {
    match target {
        "robot" => &[
            Case {
                name: "robot.extreme_numbers",
                generate: |c, r| robot_input(c, r, TextMutation::ExtremeNumbers),
            },
            Case {
                name: "robot.scaled_numbers",
                generate: |c, r| robot_input(c, r, TextMutation::ScaledNumbers),
            },
            Case {
                name: "robot.structure",
                generate: |c, r| robot_input(c, r, TextMutation::Structure),
            },
        ],
        "csv" => &[
            Case {
                name: "csv.extreme_numbers",
                generate: |c, r| csv_input(c, r, TextMutation::ExtremeNumbers, false),
            },
            Case {
                name: "csv.scaled_numbers",
                generate: |c, r| csv_input(c, r, TextMutation::ScaledNumbers, false),
            },
            Case {
                name: "csv.structure",
                generate: |c, r| csv_input(c, r, TextMutation::Structure, false),
            },
            Case {
                name: "csv.calibrate",
                generate: |c, r| csv_input(c, r, TextMutation::ScaledNumbers, true),
            },
        ],
        "kinematics" => &[
            kin_case!("kinematics.chain_inverse", 0, false),
            kin_case!("kinematics.chain_inverse_extreme", 0, true),
            kin_case!("kinematics.chain_forward", 1, false),
            kin_case!("kinematics.chain_forward_extreme", 1, true),
            kin_case!("kinematics.general_forward", 2, false),
            kin_case!("kinematics.general_forward_extreme", 2, true),
            kin_case!("kinematics.general_inverse", 3, false),
            kin_case!("kinematics.general_inverse_extreme", 3, true),
            kin_case!("kinematics.chain_conditioning", 4, false),
            kin_case!("kinematics.chain_conditioning_extreme", 4, true),
            kin_case!("kinematics.general_conditioning", 5, false),
            kin_case!("kinematics.state_conditioning_extreme", 6, true),
            kin_case!("kinematics.model_jacobian", 7, false),
            kin_case!("kinematics.model_jacobian_extreme", 7, true),
            kin_case!("kinematics.model_round_trip", 8, false),
            kin_case!("kinematics.model_round_trip_extreme", 8, true),
        ],
        "dynamics" => &[
            Case {
                name: "dynamics.inverse",
                generate: |c, r| dyn_input(c, r, false, false),
            },
            Case {
                name: "dynamics.inverse_extreme",
                generate: |c, r| dyn_input(c, r, false, true),
            },
            Case {
                name: "dynamics.forward",
                generate: |c, r| dyn_input(c, r, true, false),
            },
            Case {
                name: "dynamics.forward_extreme",
                generate: |c, r| dyn_input(c, r, true, true),
            },
        ],
        "calibration" => &[
            cal_case!("calibration.nonparallel", 0, 0),
            cal_case!("calibration.parallel", 1, 0),
            cal_case!("calibration.explicit", 2, 0),
            cal_case!("calibration.extreme_cells", 3, 1),
            cal_case!("calibration.blunder", 3, 2),
            cal_case!("calibration.degenerate", 3, 3),
        ],
        "simulation" => &[
            Case {
                name: "simulation.run",
                generate: |c, r| sim_input(c, r, 0),
            },
            Case {
                name: "simulation.extreme_options",
                generate: |c, r| sim_input(c, r, 1),
            },
            Case {
                name: "simulation.huge_work",
                generate: |c, r| sim_input(c, r, 2),
            },
        ],
        "general_calibration" => &[
            gen_cal_case!("general_calibration.clean", 0),
            gen_cal_case!("general_calibration.extreme_options", 1),
            gen_cal_case!("general_calibration.extreme_priors", 2),
            gen_cal_case!("general_calibration.extreme_outlier_options", 3),
            gen_cal_case!("general_calibration.extreme_cells", 4),
            gen_cal_case!("general_calibration.degenerate", 5),
        ],
        "pose_design" => &[
            design_case!("pose_design.d_optimal", 0, 0),
            design_case!("pose_design.d_optimal_extreme", 0, 1),
            design_case!("pose_design.d_optimal_shapes", 0, 2),
            design_case!("pose_design.observability", 1, 0),
            design_case!("pose_design.observability_extreme", 1, 1),
            design_case!("pose_design.observability_shapes", 1, 2),
            design_case!("pose_design.pose_rows", 2, 0),
            design_case!("pose_design.pose_rows_out_of_range", 2, 2),
            design_case!("pose_design.general", 3, 0),
            design_case!("pose_design.general_extreme", 3, 1),
            design_case!("pose_design.general_observability", 4, 0),
            design_case!("pose_design.general_observability_extreme", 4, 1),
        ],
        "identification" => &[
            ident_case!("identification.regressor", 0, 0),
            ident_case!("identification.regressor_extreme", 0, 1),
            ident_case!("identification.base_parameters", 1, 0),
            ident_case!("identification.base_parameters_extreme", 1, 1),
            ident_case!("identification.base_parameters_options", 1, 2),
            ident_case!("identification.estimate", 2, 0),
            ident_case!("identification.estimate_extreme", 2, 1),
            ident_case!("identification.estimate_options", 2, 2),
            ident_case!("identification.states", 3, 0),
            ident_case!("identification.states_extreme", 3, 1),
            ident_case!("identification.states_options", 3, 2),
            ident_case!("identification.excitation", 4, 0),
            ident_case!("identification.excitation_options", 4, 2),
            ident_case!("identification.excitation_huge_duration", 4, 3),
            ident_case!("identification.condition_number", 5, 0),
            ident_case!("identification.condition_number_extreme", 5, 1),
            ident_case!("identification.condition_number_non_finite", 5, 3),
            ident_case!("identification.physical", 6, 0),
            ident_case!("identification.physical_extreme", 6, 1),
        ],
        "export" => &[
            Case {
                name: "export.names",
                generate: |c, r| Input::Export(crate::more::export_input(c, r, 0)),
            },
            Case {
                name: "export.values",
                generate: |c, r| Input::Export(crate::more::export_input(c, r, 1)),
            },
            Case {
                name: "export.options",
                generate: |c, r| Input::Export(crate::more::export_input(c, r, 2)),
            },
        ],
        "plan" => &[
            plan_case!("plan.helix", 0),
            plan_case!("plan.line", 1),
            plan_case!("plan.segments", 2),
            plan_case!("plan.polyline", 3),
            plan_case!("plan.waypoints", 4),
            plan_case!("plan.gcode", 5),
            plan_case!("plan.extreme_limits", 6),
            plan_case!("plan.friction", 7),
            plan_case!("plan.sample_count_overflow", 8),
            plan_case!("plan.segment_below_rounding", 9),
            plan_case!("plan.grid_share_overflow", 10),
            plan_case!("plan.arc_axis_overflow", 11),
        ],
        "instruments" => &[
            instrument_case!("instruments.ballbar_extreme_numbers", ExtremeNumbers, 0),
            instrument_case!("instruments.ballbar_structure", Structure, 0),
            instrument_case!("instruments.probe_extreme_numbers", ExtremeNumbers, 1),
            instrument_case!("instruments.probe_structure", Structure, 1),
            instrument_case!("instruments.both_scaled_numbers", ScaledNumbers, 2),
        ],
        _ => &[],
    }
}

/// Every target name, in the order `--target all` runs them.
pub const TARGETS: [&str; 12] = [
    "robot",
    "csv",
    "kinematics",
    "dynamics",
    "calibration",
    "simulation",
    "general_calibration",
    "pose_design",
    "identification",
    "export",
    "plan",
    "instruments",
];
