"""The exported URDF and its closure list in Pinocchio: the tree closes the loops at the
reference configuration, and `constraintDynamics` with the listed closures gives our q̈.

Pinocchio (`pip install pin`, ~380 MB installed) is not installed by `.ci/run`; these tests are
skipped without it (GANTRY_TAU_REQUIRE_PINOCCHIO=1 makes its absence an error). Run this file
as a script to print the numbers.
"""

import json
import os

import numpy as np
import pytest

import gantry_tau as gt

if os.environ.get("GANTRY_TAU_REQUIRE_PINOCCHIO"):
    import pinocchio as pin
else:
    pin = pytest.importorskip("pinocchio")


def build(robot, q_ref, point_radius=None):
    urdf, text = robot.to_urdf(q=list(q_ref), point_radius=point_radius)
    closures = json.loads(text)
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    q = pin.neutral(model)
    for name, value in closures["reference"].items():
        j = model.joints[model.getJointId(name)]
        if j.nq == 1:
            q[j.idx_q] = value
        else:  # a continuous joint: (cos, sin)
            q[j.idx_q:j.idx_q + 2] = [np.cos(value), np.sin(value)]
    pin.framesForwardKinematics(model, data, q)
    models = pin.StdVec_RigidConstraintModel()
    datas = pin.StdVec_RigidConstraintData()
    gaps = []
    for c in closures["closures"]:
        f1 = model.getFrameId(c["frame1"], pin.FrameType.BODY)
        f2 = model.getFrameId(c["frame2"], pin.FrameType.BODY)
        p1, p2 = np.array(c["point1_m"]), np.array(c["point2_m"])
        gaps.append(np.linalg.norm(data.oMf[f1] * p1 - data.oMf[f2] * p2))
        a, b = model.frames[f1], model.frames[f2]
        cm = pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model,
                                      a.parentJoint, a.placement * pin.SE3(np.eye(3), p1),
                                      b.parentJoint, b.placement * pin.SE3(np.eye(3), p2),
                                      pin.ReferenceFrame.LOCAL)
        models.append(cm)
        datas.append(cm.createData())
    tcp = data.oMf[model.getFrameId("tcp", pin.FrameType.BODY)].translation
    return model, data, q, models, datas, closures, max(gaps), tcp


def cases():
    rng = np.random.default_rng(5)
    out = []
    for name in ("lth-prototype", "sec2d-test"):
        robot = gt.Robot.sample(name)
        x = rng.uniform([0.3, 2.1, -0.9], [1.2, 2.5, -0.5], size=(3, 3))
        for q in robot.ik(x, model="general")[0]:
            out.append((robot, q, rng.uniform(-100, 100, 3)))
    return out


CASES = cases()


def agreement(point_radius=None):
    worst = 0.0
    for robot, q_ref, tau in CASES:
        model, data, q, models, datas, closures, _, _ = build(robot, q_ref, point_radius)
        pin.initConstraintDynamics(model, data, models, datas)
        scale = np.array(closures["cart_scale"])
        adr = [model.joints[model.getJointId(f"cart{i + 1}")].idx_v for i in range(3)]
        forces = np.zeros(model.nv)
        forces[adr] = tau / scale
        ddq = pin.constraintDynamics(model, data, q, np.zeros(model.nv), forces, models, datas)
        ours = robot.forward_dynamics(q_ref, np.zeros(3), tau)
        worst = max(worst, np.abs(ddq[adr] / scale - ours).max() / np.abs(ours).max())
    return worst


def test_the_tree_closes_the_listed_loops_at_the_reference():
    for robot, q_ref, _ in CASES:
        model, *_, closures, gap, tcp = build(robot, q_ref)
        assert model.nv == 3 + 21 and len(closures["closures"]) == 5
        assert gap < 1e-12
        np.testing.assert_allclose(tcp, robot.fk(q_ref, model="general")[0], rtol=0, atol=1e-12)


def test_constraint_dynamics_at_rest_matches_ours():
    assert agreement() < 1e-6


if __name__ == "__main__":
    print("pinocchio", pin.__version__, len(CASES), "states at rest")
    print("point radius 1 mm:", agreement())
    print("point radius 0.1 mm:", agreement(1e-4))
