#!/usr/bin/env python3
"""Golden values for the kinematics of gantry-tau, from an independent NumPy implementation.

Not run in CI. Regenerate with

    python3 -m venv /tmp/venv-kin && /tmp/venv-kin/bin/pip install numpy
    /tmp/venv-kin/bin/python tools/golden_kinematics.py

It reads the sample robot files in crates/gantry-tau/src/robot/samples/ (tomllib, Python 3.11)
and writes crates/gantry-tau/tests/data/kinematics_golden.json, which the Rust test
`kinematics::golden_values_match_independent_implementation` compares at 1e-10.

Independence: nothing is shared with the Rust code but the model equations of the paper
(Dressler, Robertsson, Johansson, ICRA 2007, eqs. (1)-(3), (12), (14), Sec. II-D):
- per-chain IK: the textbook quadratic formula for |x - a_i - c_i q|^2 = L_i^2;
- per-chain FK: subtract the sphere equations pairwise (two planes), intersect them in a line,
  intersect the line with sphere 1 (a different construction from the Rust trilateration frame);
- J^-1 = diag(c_i . D_i)^-1 [D_1; D_2; D_3], J = its matrix inverse (numpy.linalg.inv);
- general model: Newton's method on the six closures with the plate orientation as an
  *absolute* rotation vector theta (R = exp([theta]x) by Rodrigues) and a central-difference
  Jacobian, iterated until the update stops shrinking (round-off); the Rust code uses
  multiplicative updates and the analytic Jacobian.

Format (JSON, SI units, matrices as lists of rows, world frame):
{
  "format": 1,
  "generator": "tools/golden_kinematics.py",
  "chain": [                       # per-chain models
    {
      "robot": "lth-prototype",    # sample name
      "model": "nonparallel",      # "nonparallel": ChainModel::nonparallel(robot)
                                   # "parallel": ChainModel::parallel(robot, None) (mean c_i)
      "cases": [
        {
          "tcp": [x, y, z],        # TCP, m
          "roots": [[ahead, behind] x 3],   # the two IK roots per chain, m;
                                   # ahead: c_i . (x - a_i - c_i q) > 0
          "ik": [[q1, q2, q3] x 8],         # branch n takes root (n >> i) & 1 on chain i
          "jinv": 3x3,             # J^-1 at (tcp, ik[0]), eq. (12)
          "j": 3x3,                # J = (J^-1)^-1, eq. (14)
          "fk_q": [q1, q2, q3],    # ik[0] + (0.01, -0.02, 0.015) m
          "fk": [[x, y, z] x 2]    # FK of fk_q: [det[D1;D2;D3] > 0, det < 0]
        }, ...
      ]
    }, ...
  ],
  "general": [                     # general model (Sec. II-D)
    {
      "robot": "sec2d-test",
      "cases": [
        {
          "tcp": [x, y, z],        # IK input, m
          "ik_q": [q1, q2, q3],    # IK (configured branch: all "ahead"), m
          "ik_rotation": 3x3,      # plate orientation world_from_plate at the IK solution
          "fk_q": [q1, q2, q3],    # ik_q + (0.01, -0.02, 0.015) m
          "fk_position": [x, y, z],  # plate-frame origin for fk_q, m
          "fk_rotation": 3x3       # plate orientation for fk_q
        }, ...
      ]
    }, ...
  ]
}
"""

import json
import pathlib
import tomllib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
SAMPLES = ROOT / "crates/gantry-tau/src/robot/samples"
OUT = ROOT / "crates/gantry-tau/tests/data/kinematics_golden.json"
FK_OFFSET = np.array([0.01, -0.02, 0.015])


def poses():
    """20 fixed TCPs in X in [0, 1.5], Y in [2.0, 2.6], Z in [-1.0, -0.4] m (Halton 2, 3, 5)."""

    def halton(n, b):
        f, r = 1.0, 0.0
        while n > 0:
            f /= b
            r += f * (n % b)
            n //= b
        return r

    return [
        np.array(
            [1.5 * halton(n, 2), 2.0 + 0.6 * halton(n, 3), -1.0 + 0.6 * halton(n, 5)]
        )
        for n in range(1, 21)
    ]


def load(name):
    with open(SAMPLES / f"{name}.toml", "rb") as f:
        return tomllib.load(f)


def tracks(robot):
    out = []
    for t in robot["tracks"]:
        d = np.array(t["direction"], dtype=float)
        scale = t.get("scale", 1.0)
        out.append((np.array(t["origin"], dtype=float), d / np.linalg.norm(d) * scale))
    return out


def chain_model(robot, layout):
    """[(L_i, a_i, c_i)] of the representative (first) link of each cluster, R = I."""
    tr = tracks(robot)
    tcp = np.array(robot["plate"].get("tcp", [0.0, 0.0, 0.0]), dtype=float)
    mean_c = sum(c for _, c in tr) / 3.0
    model = []
    for i in range(3):
        link = next(l for l in robot["links"] if l["chain"] == i + 1)
        o, c = tr[i]
        a = o + np.array(link["cart_joint"]) - np.array(link["plate_joint"]) + tcp
        model.append((link["length"], a, c if layout == "nonparallel" else mean_c))
    return model


def ik_roots(model, x):
    roots = []
    for length, a, c in model:
        w = x - a
        A, B, C = c @ c, -2.0 * (c @ w), w @ w - length**2
        disc = B * B - 4 * A * C
        assert disc > 0, "unreachable golden pose"
        r = np.sqrt(disc)
        q1, q2 = (-B - r) / (2 * A), (-B + r) / (2 * A)
        # ahead: c . (w - c q) > 0
        ahead, behind = (q1, q2) if c @ (w - c * q1) > 0 else (q2, q1)
        roots.append([ahead, behind])
    return roots


def fk_both(model, q):
    centres = [a + c * qi for (_, a, c), qi in zip(model, q)]
    r2 = [length**2 for length, _, _ in model]
    s1, s2, s3 = centres
    # |x - s_i|^2 = r_i^2; subtracting sphere 1: 2 (s_i - s1) . x = r1^2 - r_i^2 + |s_i|^2 - |s1|^2
    n = np.array([2 * (s2 - s1), 2 * (s3 - s1)])
    rhs = np.array(
        [r2[0] - r2[1] + s2 @ s2 - s1 @ s1, r2[0] - r2[2] + s3 @ s3 - s1 @ s1]
    )
    u = np.cross(n[0], n[1])
    # a point on the line: minimum-norm solution of the 2x3 system
    p0 = np.linalg.lstsq(n, rhs, rcond=None)[0]
    # |p0 + t u - s1|^2 = r1^2
    d = p0 - s1
    A, B, C = u @ u, 2 * (u @ d), d @ d - r2[0]
    disc = B * B - 4 * A * C
    assert disc > 0, "no assembly at golden pose"
    sols = [p0 + u * (-B + s * np.sqrt(disc)) / (2 * A) for s in (1.0, -1.0)]

    def det(x):
        return np.linalg.det(np.array([x - s for s in centres]))

    sols.sort(key=lambda x: -det(x))
    assert det(sols[0]) > 0 > det(sols[1])
    return sols


def jinv(model, x, q):
    rows = []
    for (_, a, c), qi in zip(model, q):
        d = x - a - c * qi
        rows.append(d / (c @ d))
    return np.array(rows)


def rodrigues(theta):
    t = np.linalg.norm(theta)
    k = np.array(
        [[0, -theta[2], theta[1]], [theta[2], 0, -theta[0]], [-theta[1], theta[0], 0]]
    )
    if t < 1e-12:
        return np.eye(3) + k + k @ k / 2
    return np.eye(3) + np.sin(t) / t * k + (1 - np.cos(t)) / t**2 * (k @ k)


def closures(robot, q, x, rot):
    tr = tracks(robot)
    res = []
    for link in robot["links"]:
        o, c = tr[link["chain"] - 1]
        cart = o + c * q[link["chain"] - 1] + np.array(link["cart_joint"])
        plate = x + rot @ np.array(link["plate_joint"])
        d = plate - cart
        res.append(d @ d - link["length"] ** 2)
    return np.array(res)


def newton(f, z0):
    """Newton with a central-difference Jacobian until the step stops shrinking."""
    z = np.array(z0, dtype=float)
    last = np.inf
    for _ in range(100):
        jac = np.empty((6, 6))
        for k in range(6):
            e = np.zeros(6)
            e[k] = 1e-7
            jac[:, k] = (f(z + e) - f(z - e)) / 2e-7
        step = np.linalg.solve(jac, -f(z))
        z = z + step
        size = np.linalg.norm(step)
        if size < 1e-15 or (size < 1e-12 and size >= last):
            break
        last = size
    assert np.max(np.abs(f(z))) < 1e-12, f(z)
    return z


def general_ik(robot, tcp_world, q0):
    t = np.array(robot["plate"].get("tcp", [0.0, 0.0, 0.0]), dtype=float)

    def f(z):
        rot = rodrigues(z[3:])
        return closures(robot, z[:3], tcp_world - rot @ t, rot)

    z = newton(f, np.concatenate([q0, np.zeros(3)]))
    return z[:3], rodrigues(z[3:])


def general_fk(robot, q, x0, theta0):
    def f(z):
        return closures(robot, q, z[:3], rodrigues(z[3:]))

    z = newton(f, np.concatenate([x0, theta0]))
    return z[:3], rodrigues(z[3:])


def log_rot(rot):
    v = 0.5 * np.array(
        [rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]]
    )
    s, c = np.linalg.norm(v), 0.5 * (np.trace(rot) - 1)
    return v if s < 1e-300 else v * np.arctan2(s, c) / s


def lst(a):
    return np.asarray(a, dtype=float).tolist()


def dump(out):
    """JSON with one case per line (round-trip float precision)."""

    def sets(key):
        blocks = []
        for s in out[key]:
            head = {k: v for k, v in s.items() if k != "cases"}
            cases = ",\n    ".join(json.dumps(c) for c in s["cases"])
            blocks.append(f'  {json.dumps(head)[:-1]}, "cases": [\n    {cases}\n  ]}}')
        return ",\n".join(blocks)

    return (
        f'{{"format": {out["format"]}, "generator": "{out["generator"]}",\n'
        f' "chain": [\n{sets("chain")}\n ],\n "general": [\n{sets("general")}\n ]}}\n'
    )


def main():
    chain_sets = [
        ("lth-prototype", "nonparallel"),
        ("lth-prototype", "parallel"),
        ("ideal", "parallel"),
        ("sec2d-test", "nonparallel"),
    ]
    out = {"format": 1, "generator": "tools/golden_kinematics.py", "chain": [], "general": []}
    for name, layout in chain_sets:
        model = chain_model(load(name), layout)
        cases = []
        for x in poses():
            roots = ik_roots(model, x)
            ik = [
                [roots[i][(n >> i) & 1] for i in range(3)] for n in range(8)
            ]
            ji = jinv(model, x, np.array(ik[0]))
            fk_q = np.array(ik[0]) + FK_OFFSET
            cases.append(
                {
                    "tcp": lst(x),
                    "roots": lst(roots),
                    "ik": lst(ik),
                    "jinv": lst(ji),
                    "j": lst(np.linalg.inv(ji)),
                    "fk_q": lst(fk_q),
                    "fk": lst(fk_both(model, fk_q)),
                }
            )
        out["chain"].append({"robot": name, "model": layout, "cases": cases})
    for name in ["sec2d-test", "lth-prototype"]:
        robot = load(name)
        model = chain_model(robot, "nonparallel")
        cases = []
        for x in poses():
            q0 = np.array([r[0] for r in ik_roots(model, x)])
            q, rot = general_ik(robot, x, q0)
            fk_q = q + FK_OFFSET
            t = np.array(robot["plate"].get("tcp", [0.0, 0.0, 0.0]), dtype=float)
            pos, frot = general_fk(robot, fk_q, x - rot @ t, log_rot(rot))
            cases.append(
                {
                    "tcp": lst(x),
                    "ik_q": lst(q),
                    "ik_rotation": lst(rot),
                    "fk_q": lst(fk_q),
                    "fk_position": lst(pos),
                    "fk_rotation": lst(frot),
                }
            )
        out["general"].append({"robot": name, "cases": cases})
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(dump(out))
    tilt = max(
        np.degrees(np.linalg.norm(log_rot(np.array(c["ik_rotation"]))))
        for c in out["general"][0]["cases"]
    )
    print(f"wrote {OUT} (max sec2d-test tilt {tilt:.3f} deg)")


if __name__ == "__main__":
    main()
