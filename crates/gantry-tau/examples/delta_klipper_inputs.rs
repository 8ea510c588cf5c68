//! Writes the Klipper inputs of the delta bed-probe study (`tests/data/delta_klipper_inputs.json`),
//! which `tools/klipper_delta.py` runs Klipper's `DELTA_CALIBRATE` on.
//!
//! Usage: `cargo run --release -p gantry-tau --example delta_klipper_inputs -- OUT.json`

use gantry_tau::calibration::delta::study::{self, BedPlan, DeltaErrors};
use gantry_tau::robot::samples;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .ok_or("usage: delta_klipper_inputs OUT.json")?;
    let data = study::generate(
        &samples::linear_delta(),
        &DeltaErrors::default(),
        &BedPlan::default(),
    )?;
    std::fs::write(&out, serde_json::to_string_pretty(&data.klipper)? + "\n")?;
    println!(
        "wrote {out}: {} bed heights, {} block heights, {} export-check points",
        data.klipper.heights.len(),
        data.klipper.block_heights.len(),
        data.klipper.export_check.stable_positions.len()
    );
    Ok(())
}
