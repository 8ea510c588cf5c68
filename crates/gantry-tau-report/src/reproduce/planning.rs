//! The planning section of the `reproduce` report (beyond the paper): the helix as fast as the
//! drives allow, planned with the nominal and with the identified model.

use gantry_tau::api::reproduce::PlanningSection;
use gantry_tau::api::reproduce::planning::LIMITS;

/// Whether a force ratio holds the limit (to the check's tolerance).
fn verdict(ratio: f64) -> &'static str {
    if ratio <= 1.0 + 1e-9 {
        "within the limit"
    } else {
        "over the limit"
    }
}

/// The section: both plans' durations and their peak force on the true plant.
pub(super) fn section(p: &PlanningSection) -> String {
    let (v, a, f) = LIMITS;
    format!(
        "\n\n## Beyond the paper: the helix as fast as the drives allow\n\n\
         Two turns of the helix, planned time-optimally (`gantry-tau plan`, reachability \
         analysis, every limit checked at 1 kHz; `docs/motion.md`) within {v} m/s, {a} m/s² and \
         {f} N per cart: once with the nominal model (rigid body, no friction), once with the \
         identified model and its friction. Each plan's forces are then the true plant's exact \
         inverse dynamics (its masses and friction) at every sample.\n\n\
         | plan | duration (s) | peak force on the plant / limit | |\n\
         |---|---|---|---|\n\
         | nominal model | {:.4} | {:.4} | {} |\n\
         | identified model with friction | {:.4} | {:.4} | {} |\n\
         | identified model with friction, to {:.0} % of the force | {:.4} | {:.4} | {} |\n\n\
         The nominal plan does not know the plant's heavier carts, its plate's centre of mass and \
         its friction: it asks for more force than the drives have. The identified model is \
         right to ~0.2 % (above), so its plan meets the limit to about that; a small margin \
         leaves the rest to the PID.\n",
        p.nominal_duration_s,
        p.nominal_force_ratio_on_plant,
        verdict(p.nominal_force_ratio_on_plant),
        p.identified_duration_s,
        p.identified_force_ratio_on_plant,
        verdict(p.identified_force_ratio_on_plant),
        p.force_margin * 100.0,
        p.margin_duration_s,
        p.margin_force_ratio_on_plant,
        verdict(p.margin_force_ratio_on_plant),
    )
}

/// One line for the printed summary.
pub(super) fn summary(p: &PlanningSection) -> String {
    format!(
        "time-optimal helix: {:.4} s with the nominal model (peak force on the plant {:.3} × limit), {:.4} s with the identified one ({:.4} ×), {:.4} s to {:.0} % ({:.4} ×)",
        p.nominal_duration_s,
        p.nominal_force_ratio_on_plant,
        p.identified_duration_s,
        p.identified_force_ratio_on_plant,
        p.margin_duration_s,
        p.force_margin * 100.0,
        p.margin_force_ratio_on_plant
    )
}
