//! A user-written controller in the simulation loop: computed torque on the carts,
//! $\tau = \hat M(q)\,(\ddot q_{ref} + k_p e + k_d \dot e) + \hat h(q, \dot q) - \hat Q_g(q)$ with
//! $e = q_{ref} - q$, evaluated by the inverse dynamics of the controller's model
//! ([`Model::inverse_dynamics`]), plugged into [`run`] through the [`Controller`] trait (no
//! separate feedforward: the model term is the feedforward). Compared with the paper's PID plus
//! feedforward on the same 5 s helix.
//!
//! The chain: trajectory → samples at the control rate → cart reference by the IK of the
//! controller's model → loop on the general-model plant (RK4, zero-order hold).
//!
//! Run: `cargo run --release -p gantry-tau --example custom_controller`

use gantry_tau::Model;
use gantry_tau::dynamics::Friction;
use gantry_tau::math::Vec3;
use gantry_tau::robot::samples;
use gantry_tau::simulation::reference::generate;
use gantry_tau::simulation::trajectory::sample;
use gantry_tau::simulation::{
    CheckOptions, Controller, GeneralPlant, Helix, JointReference, NoFeedforward, PaperFeedforward,
    Pid, PidGains, RunOptions, SimulationError, SimulationResult, Summary, run,
};
use gantry_tau::{ModelKind, dynamics::DynamicsError};

/// Computed torque with the inverse dynamics of `model`: poles of the error dynamics
/// $\ddot e + k_d\dot e + k_p e = 0$ at $s = -\omega$ (double), $k_p = \omega^2$, $k_d = 2\omega$.
struct ComputedTorque {
    model: Model,
    kp: f64,
    kd: f64,
    /// The first model failure (the loop goes on with the last good command).
    failure: Option<DynamicsError>,
    last: Vec3,
}

impl ComputedTorque {
    fn new(model: Model, omega: f64) -> Self {
        Self {
            model,
            kp: omega * omega,
            kd: 2.0 * omega,
            failure: None,
            last: Vec3::zeros(),
        }
    }
}

impl Controller for ComputedTorque {
    fn reset(&mut self) {
        self.failure = None;
        self.last = Vec3::zeros();
    }

    fn command(&mut self, _t: f64, q: &Vec3, qd: &Vec3, r: &JointReference) -> Vec3 {
        let qdd = r.qdd + (r.q - q) * self.kp + (r.qd - qd) * self.kd;
        match self.model.inverse_dynamics(q, qd, &qdd) {
            Ok(tau) => self.last = tau,
            Err(e) => {
                self.failure.get_or_insert(e);
            }
        }
        self.last
    }
}

fn print(name: &str, r: &SimulationResult) {
    let s: &Summary = &r.summary;
    println!(
        "{name:<44} cart error max {:7.4} mm, TCP error RMS {:7.4} mm, controller output max {:7.2} N",
        s.cart_error_max.iter().fold(0.0_f64, |a, b| a.max(*b)) * 1e3,
        s.tcp_error_rms * 1e3,
        s.pid_force_max_overall
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let t0 = std::time::Instant::now();
    let plant_robot = samples::sec2d_test();
    let rate = 1000.0;
    let helix = Helix {
        duration: 5.0,
        ..Helix::default()
    };
    let trajectory = sample(&helix, rate)?;
    let options = RunOptions {
        initial_offset: Vec3::new(1e-3, -1e-3, 0.5e-3),
        settling_time: 2.0,
        ..RunOptions::default()
    };
    println!(
        "plant {}, 5 s helix at {rate} Hz, start 1 mm off the reference; after 2 s:",
        plant_robot.params().name
    );
    for kind in [ModelKind::Nonparallel, ModelKind::General] {
        // The controller knows the plant's geometry; the non-parallel model ignores the tilt.
        let model = Model::new(&plant_robot, kind)?;
        let reference = generate(&model, &trajectory, &CheckOptions::default())?;
        let mut plant = GeneralPlant::new(plant_robot.clone(), Friction::default());
        let mut ct = ComputedTorque::new(model.clone(), 30.0);
        let result = run(
            &mut plant,
            &mut ct,
            &mut NoFeedforward,
            &trajectory,
            &reference,
            &options,
        )?;
        if let Some(e) = ct.failure {
            return Err(Box::new(SimulationError::Dynamics(e)));
        }
        let result = result.completed()?;
        // The log's "PID" column is the controller's whole output here.
        print(&format!("computed torque, {} model", kind.name()), &result);
        if let Model::Chain(chain) = &model {
            let mut plant = GeneralPlant::new(plant_robot.clone(), Friction::default());
            let mut pid = Pid::new(PidGains::default(), 1.0 / rate)?;
            let mut ff = PaperFeedforward::new(chain)?;
            let pid_run = run(
                &mut plant,
                &mut pid,
                &mut ff,
                &trajectory,
                &reference,
                &options,
            )?
            .completed()?;
            print("PID + paper's feedforward, nonparallel model", &pid_run);
        }
    }
    println!(
        "(controller output: the PID alone, or the whole computed torque; the non-parallel \
         model ignores the plate tilt, hence its TCP error; {:.2} s)",
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
