"""The exported MJCF in MuJoCo: it loads, is assembled at its reference configuration, and its
constrained forward dynamics at rest is ours (docs/export.md).

MuJoCo's constraints are soft (regularised by (1 - d)/d times its diagonal estimate of the
constraint-space inverse inertia, d ≤ 0.9999), so three comparisons are made per state:
`raw` (mj_forward at d = 0.9999), `extrapolated` (Richardson extrapolation of mj_forward over
d = 0.9999, 0.9998, 0.9996 to a hard constraint; the error is a power series in (1 - d)/d) and
`kkt` (a hard KKT solve with MuJoCo's own mass matrix, bias forces and constraint Jacobian: the
model itself, without MuJoCo's solver). MuJoCo's constraint acceleration omits the J̇ q̇ term, so
its solver is compared at rest; with velocities only the KKT solve is (J̇ v by central
differences of MuJoCo's constraint Jacobian). Run this file as a script to print the numbers.
"""

import os

import numpy as np
import pytest

import gantry_tau as gt

if os.environ.get("GANTRY_TAU_REQUIRE_MUJOCO"):
    import mujoco
else:
    mujoco = pytest.importorskip("mujoco")

INERTIA = """
[plate]
mass = 10.0
com = [0.03, -0.02, 0.05]
inertia = [[0.20, 0.01, -0.02], [0.01, 0.15, 0.03], [-0.02, 0.03, 0.25]]
"""


def with_inertia(robot):
    """The robot with the plate of docs/dynamics.md's "sec2d + inertia" case."""
    text = robot.to_toml()
    start = text.index("[plate]")
    rest = text[start:].split("\n[", 1)
    tail = "\n[" + rest[1] if len(rest) > 1 else ""
    tcp = [line for line in rest[0].splitlines() if line.startswith("tcp")]
    return gt.Robot.from_toml(text[:start] + INERTIA + "\n".join(tcp) + "\n" + tail)


def load(robot, q, **options):
    model = mujoco.MjModel.from_xml_string(robot.to_mjcf(q=list(q), **options))
    return model, mujoco.MjData(model)


def cart_dofs(model):
    adr = [model.jnt_dofadr[model.joint(f"cart{i + 1}").id] for i in range(3)]
    scale = 1.0 / model.actuator_gear[:3, 0]
    return adr, scale


def mj_qdd(model, data, tau):
    data.ctrl[:] = tau
    mujoco.mj_forward(model, data)
    adr, scale = cart_dofs(model)
    return data.qacc[adr] / scale


def kkt_qdd(model, data, tau):
    """q̈ of the hard constraints from MuJoCo's M, bias and constraint Jacobian."""
    data.ctrl[:] = tau
    mujoco.mj_forward(model, data)
    nv, ne = model.nv, data.nefc
    m = np.zeros((nv, nv))
    mujoco.mj_fullM(model, m, data.qM) if hasattr(data, "qM") else mujoco.mj_fullM(model, data, m)
    j = data.efc_J.reshape(ne, nv)
    rhs = data.qfrc_actuator + data.qfrc_passive - data.qfrc_bias
    kkt = np.block([[m, j.T], [j, np.zeros((ne, ne))]])
    sol = np.linalg.lstsq(kkt, np.concatenate([rhs, np.zeros(ne)]), rcond=None)[0]
    adr, scale = cart_dofs(model)
    return sol[adr] / scale


def extrapolated_qdd(model, data, tau, impedances=(0.9999, 0.9998, 0.9996)):
    eps, qdd = [], []
    for d in impedances:
        model.eq_solimp[:, 0] = d
        model.eq_solimp[:, 1] = d
        eps.append((1 - d) / d)
        qdd.append(mj_qdd(model, data, tau))
    coeffs = np.linalg.solve(np.vander(eps, len(eps)), np.array(qdd))
    return coeffs[-1]


def cases():
    rng = np.random.default_rng(2007)
    lth, sec2d = gt.Robot.sample("lth-prototype"), gt.Robot.sample("sec2d-test")
    out = []
    for name, robot in [("lth-prototype", lth), ("sec2d-test", sec2d),
                        ("sec2d+inertia", with_inertia(sec2d))]:
        x = rng.uniform([0.3, 2.1, -0.9], [1.2, 2.5, -0.5], size=(4, 3))
        q, status = robot.ik(x, model="general")
        assert (status == 0).all()
        for qi in q:
            out.append((name, robot, qi, rng.uniform(-100, 100, 3)))
    return out


CASES = cases()


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def agreement(point_radius=None):
    """Largest relative q̈ difference of each comparison over CASES."""
    worst = {"raw": 0.0, "extrapolated": 0.0, "kkt": 0.0}
    for _, robot, q, tau in CASES:
        ours = robot.forward_dynamics(q, np.zeros(3), tau)
        options = {} if point_radius is None else {"point_radius": point_radius}
        model, data = load(robot, q, **options)
        worst["kkt"] = max(worst["kkt"], rel(kkt_qdd(model, data, tau), ours))
        worst["raw"] = max(worst["raw"], rel(mj_qdd(model, data, tau), ours))
        worst["extrapolated"] = max(worst["extrapolated"],
                                    rel(extrapolated_qdd(model, data, tau), ours))
    return worst


@pytest.mark.parametrize("name,robot,q,tau", CASES[::4], ids=lambda v: v if isinstance(v, str) else "")
def test_the_model_loads_assembled_with_the_robot_s_parts(name, robot, q, tau):
    model, data = load(robot, q)
    assert (model.nbody, model.njnt, model.nv, model.neq, model.nu) == (11, 10, 27, 6, 3)
    mujoco.mj_forward(model, data)
    assert data.nefc == 18 and np.abs(data.efc_pos).max() < 1e-12
    tcp, _ = robot.fk(q, model="general")
    np.testing.assert_allclose(data.site("tcp").xpos, tcp, rtol=0, atol=1e-12)
    masses = model.body_mass[1:].sum()
    toml = robot.to_toml()
    assert masses == pytest.approx(sum(float(line.split("=")[1]) for line in toml.splitlines()
                                       if line.startswith(("cart_mass", "mass"))), rel=1e-12)


def test_constrained_forward_dynamics_at_rest_matches_ours():
    worst = agreement()
    assert worst["kkt"] < 1e-6, worst
    assert worst["extrapolated"] < 1e-6, worst
    # MuJoCo's own soft solution, at the softest regularisation it allows.
    assert worst["raw"] < 1e-2, worst
    fine = agreement(point_radius=1e-4)
    assert fine["kkt"] < 1e-8, fine


def consistent_qvel(model, data, qd):
    """MuJoCo velocities for cart velocities qd (m/s): the carts' s q̇, no link spin, and the
    rest solving the 18 velocity constraints efc_J v = 0."""
    mujoco.mj_forward(model, data)
    nv = model.nv
    adr, scale = cart_dofs(model)
    rows, rhs = [data.efc_J.reshape(data.nefc, nv)], [np.zeros(data.nefc)]
    fixed = np.zeros((9, nv))
    for i, a in enumerate(adr):
        fixed[i, a] = 1.0
    for k in range(6):
        fixed[3 + k, model.jnt_dofadr[model.joint(f"link{k + 1}").id] + 2] = 1.0  # local z: spin
    rows.append(fixed)
    rhs.append(np.concatenate([np.asarray(qd) * scale, np.zeros(6)]))
    return np.linalg.solve(np.vstack(rows), np.concatenate(rhs))


def jacobian_at(model, data, qpos):
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    return data.efc_J.reshape(data.nefc, model.nv).copy()


def kkt_qdd_moving(model, data, qd, tau, h=1e-6):
    """q̈ of the hard constraints at cart velocities qd, with the J̇ v term (which MuJoCo's
    solver omits) by central differences of MuJoCo's constraint Jacobian along v."""
    v = consistent_qvel(model, data, qd)
    q0 = data.qpos.copy()
    plus, minus = q0.copy(), q0.copy()
    mujoco.mj_integratePos(model, plus, v, h)
    mujoco.mj_integratePos(model, minus, v, -h)
    jdot_v = (jacobian_at(model, data, plus) - jacobian_at(model, data, minus)) @ v / (2 * h)
    data.qpos[:] = q0
    data.qvel[:] = v
    data.ctrl[:] = tau
    mujoco.mj_forward(model, data)
    nv, ne = model.nv, data.nefc
    m = np.zeros((nv, nv))
    mujoco.mj_fullM(model, m, data.qM) if hasattr(data, "qM") else mujoco.mj_fullM(model, data, m)
    j = data.efc_J.reshape(ne, nv)
    kkt = np.block([[m, j.T], [j, np.zeros((ne, ne))]])
    rhs = np.concatenate([data.qfrc_actuator + data.qfrc_passive - data.qfrc_bias, -jdot_v])
    sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
    adr, scale = cart_dofs(model)
    return sol[adr] / scale


def moving_agreement():
    """Largest relative q̈ difference of the KKT solve with velocities (|q̇_i| ≤ 1 m/s)."""
    rng = np.random.default_rng(11)
    worst = 0.0
    for _, robot, q, tau in CASES:
        qd = rng.uniform(-1.0, 1.0, 3)
        ours = robot.forward_dynamics(q, qd, tau)
        model, data = load(robot, q, point_radius=1e-4)
        worst = max(worst, rel(kkt_qdd_moving(model, data, qd, tau), ours))
    return worst


def test_with_velocities_the_model_s_kkt_solution_matches_ours():
    """The velocity terms h(q, q̇) too: MuJoCo's Coriolis/centrifugal forces and the constraint
    bias J̇ v (by differences of its Jacobian) in a hard KKT solve."""
    worst = moving_agreement()
    assert worst < 1e-6, worst


def test_gravity_holds_still_under_gravity_compensation():
    _, robot, q, _ = CASES[0]
    t = robot.dynamics_terms(q)
    tau = -t["Q_g"]
    model, data = load(robot, q)
    np.testing.assert_allclose(kkt_qdd(model, data, tau), 0.0, atol=1e-7)


if __name__ == "__main__":
    print("MuJoCo", mujoco.__version__, len(CASES), "states at rest, random tau in [-100, 100] N")
    print("point radius 1 mm:  ", agreement())
    print("point radius 0.1 mm:", agreement(point_radius=1e-4))
    print("with velocities (KKT, J̇v by differences, r = 0.1 mm):", moving_agreement())
