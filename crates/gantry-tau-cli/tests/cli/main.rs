//! The command line as a specification (one integration-test binary): exit codes, JSON forms
//! scripts rely on, error messages, files written.

mod batch;
mod calibration;
mod completions;
mod delta;
mod dynamics;
mod export;
mod figures;
mod files;
mod hostile;
mod identify;
mod instruments;
mod json;
mod kill;
mod kinematics;
mod real_data;
mod report;
mod simulate;
mod util;
