//! Inverse and forward kinematics and Jacobians: `gantry-tau ik`, `fk`, `jacobian`.
