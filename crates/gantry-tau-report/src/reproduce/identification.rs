//! The dynamic-identification section of the `reproduce` report (the paper's future work).

use std::fmt::Write as _;

use gantry_tau::api::reproduce::identification::{COULOMB, VISCOUS};
use gantry_tau::api::reproduce::{IdentificationSection, ReproduceOptions};

use gantry_tau::api::simulate::every_nth;

/// The section: the plant, the four steps, the base parameters, Fig. 8 before and after.
pub(super) fn section(id: &IdentificationSection, o: &ReproduceOptions) -> String {
    let (b, a) = (&id.before, &id.after);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Dynamic identification (the paper's future work)\n\n\
         The paper ends with \"dynamic calibration of the Gantry-Tau PKM will be done\". Here the \
         plant is the control experiment's robot with its masses off — carts +15/−15/+10 %, link \
         clusters −15/+15/−10 %, plate +12 % with its centre of mass at (2, −1, 3) cm — and cart \
         friction (viscous {VISCOUS:?} N s/m, Coulomb {COULOMB:?} N), \
         `identification/plant.toml`. The controller uses the nominal robot's general model for \
         the reference (exact geometry, so that only the dynamic parameters differ).\n\n\
         1. The helix ({dur} s) with the nominal model's feedforward: PID force RMS \
         **{b_rms:.2} N** (max {b_max:.1} N).\n\
         2. One excitation experiment: Fourier series of 0.2 Hz per axis (5 harmonics, phases \
         chosen for the regressor's condition number: **{cond:.0}** against {helix_cond:.0} for \
         one turn of the helix), 20 s in closed loop with the nominal feedforward, 1 µm position \
         noise seen by the controller and 1 N force noise in the log \
         (`identification/excitation.csv`, {every}; the identification uses every sample).\n\
         3. Identification from that log ({eq} equations, rank {rank} of {p}, condition number \
         {idcond:.0}): zero-phase Butterworth filters, central differences, the zero-order-hold \
         correction, parallel filtering at 10 Hz, weighted least squares with σ's from the known \
         noise — `identification/identified.toml`. Largest deviation from the truth: \
         {worst:.2}σ.\n\
         4. The helix with the identified model's feedforward (general model plus its \
         friction): PID force RMS **{a_rms:.3} N** (max {a_max:.2} N), {pct:.2} % of step 1.\n",
        dur = o.duration,
        every = every_nth(o.log_every),
        b_rms = b.pid_force_rms_overall,
        b_max = b.pid_force_max_overall,
        cond = id.excitation_condition_number,
        helix_cond = id.helix_condition_number,
        eq = id.equations,
        rank = id.rank,
        p = id.parameters,
        idcond = id.condition_number,
        worst = id.worst_deviation_sigma,
        a_rms = a.pid_force_rms_overall,
        a_max = a.pid_force_max_overall,
        pct = 100.0 * a.pid_force_rms_overall / b.pid_force_rms_overall,
    );
    md.push_str(&table(id));
    md.push_str(
        "\nFig. 8 before (nominal feedforward) and after (identified feedforward):\n\n\
         ![Fig. 8 nominal](identification/fig8_nominal.png)\n\n\
         ![Fig. 8 identified](identification/fig8_identified.png)\n\n",
    );
    md
}

/// The identified base parameters against the nominal and the true values.
fn table(id: &IdentificationSection) -> String {
    let mut table = String::from(
        "| base parameter | unit | nominal | true | identified | σ | (identified − true)/σ |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for r in &id.table {
        let _ = writeln!(
            table,
            "| {} | {} | {:.4} | {:.4} | {:.4} | {:.2e} | {:+.2} |",
            r.formula, r.unit, r.nominal, r.truth, r.identified, r.sigma, r.deviation_sigma
        );
    }
    table
}

/// The line of the printed summary.
pub(super) fn summary(id: &IdentificationSection) -> String {
    format!(
        "dynamic identification: helix PID force RMS {:.2} N with the nominal feedforward, {:.3} N with the identified one (excitation condition number {:.0}, helix {:.0})",
        id.before.pid_force_rms_overall,
        id.after.pid_force_rms_overall,
        id.excitation_condition_number,
        id.helix_condition_number
    )
}
