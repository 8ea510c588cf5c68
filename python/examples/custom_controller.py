"""A controller written in Python in the simulation loop: computed torque on the carts,
tau = M(q)(qdd_ref + kp e + kd de) + h(q, qd) - Q_g(q), by the inverse dynamics of the
controller's model, against the built-in PID with the paper's feedforward (the Rust version is
crates/gantry-tau/examples/custom_controller.rs).

    python python/examples/custom_controller.py [DURATION_S]
"""

import sys

import numpy as np

import gantry_tau as gt


class ComputedTorque:
    """Double pole at -omega: kp = omega², kd = 2 omega."""

    def __init__(self, robot, model, omega=30.0):
        self.robot, self.model = robot, model
        self.kp, self.kd = omega**2, 2.0 * omega

    def reset(self):
        pass

    def __call__(self, t, q, qd, q_ref, qd_ref, qdd_ref):
        qdd = qdd_ref + self.kp * (q_ref - q) + self.kd * (qd_ref - qd)
        return self.robot.inverse_dynamics(q, qd, qdd, model=self.model)


duration = float(sys.argv[1]) if len(sys.argv) > 1 else 5.0
plant = gt.Robot.sample("sec2d-test")
common = dict(duration=duration, settling_time=min(2.0, duration / 2),
              initial_offset=[1e-3, -1e-3, 0.5e-3])
print(f"plant {plant.name}, {duration:g} s helix at 1 kHz, start 1 mm off; after the settling time:")
for model in ("nonparallel", "general"):
    run = gt.simulate(plant, plant, model=model, feedforward="none",
                      controller=ComputedTorque(plant, model), **common)
    s = run.summary
    print(f"computed torque, {model:11s} model: cart error max {max(s.cart_error_max_mm):.4f} mm, "
          f"TCP error RMS {s.tcp_error_rms_mm:.4f} mm, output max {s.pid_force_max_overall_n:.1f} N")
pid = gt.simulate(plant, plant, model="nonparallel", feedforward="paper", **common)
s = pid.summary
print(f"PID + paper's feedforward (nonparallel): cart error max {max(s.cart_error_max_mm):.4f} mm, "
      f"TCP error RMS {s.tcp_error_rms_mm:.4f} mm, PID max {s.pid_force_max_overall_n:.1f} N")
tilt = np.degrees(np.linalg.norm(pid.log["plate_rotation"], axis=1)).max()
print(f"(the plate tilts by up to {tilt:.2f}°, which the non-parallel model ignores)")
