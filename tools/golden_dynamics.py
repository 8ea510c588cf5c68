"""Golden vectors for the forward dynamics of the general Gantry-Tau model, from Pinocchio.

Writes crates/gantry-tau/tests/data/dynamics_golden.json. Not run in CI (the JSON is committed).

Usage (see tools/README.md):
    python3 -m venv /tmp/venv-gold && /tmp/venv-gold/bin/pip install pin numpy
    /tmp/venv-gold/bin/python tools/golden_dynamics.py

Mechanism (docs/dynamics.md §4): cart t at p_t = o_t + c_t q_t, c_t = scale_t * unit(direction_t), a
point mass; link k on chain t from A_k = p_t + e_k to B_k = x + R b_k, |B_k - A_k| = L_k, a point
mass at its midpoint; the plate a free body (mass at `com`, optional inertia about the COM).

Pinocchio model (joints added depth-first: cart, then its links, then the plate):
  * cart t: JointModelPrismaticUnaligned along unit(c_t), placed at o_t; q_pin = scale * q, so the
    actuator force conjugate to q is tau = scale * f_pin and qdd = qdd_pin / scale;
  * link k: JointModelSpherical at e_k in the cart frame; the link points along the joint's local
    +z; body = mass at (0, 0, L_k/2) with a tiny isotropic inertia EPS * m * L_k^2 about its COM;
  * plate: JointModelFreeFlyer child of the universe, mass at `com`, inertia = the file's tensor
    (or EPS * m * (1 m)^2 isotropic if none);
  * closures: one RigidConstraintModel CONTACT_3D (LOCAL) per link between the link tip
    (0, 0, L_k) and the plate joint b_k; Baumgarte gains 0 (the default), proximal mu = 0 and one
    iteration (the default ProximalSettings), i.e. a direct solve of the KKT system.
State: q -> plate pose by our own Newton on the six closures (residual <= 1e-13 m^2); each
spherical joint rotated so the link points from A_k to B_k; q̇ -> plate twist from the velocity
closure A [v; w] = B q̇, link angular velocity w_k = Δ_k x Δ̇_k / L_k^2 (no spin about the link
axis); then pin.constraintDynamics with the cart forces, and the carts' q̈ are read.

Point masses get a tiny inertia eps*m*L^2. constraintDynamics factors the KKT system through M^-1,
so its round-off grows like u/eps (measured: rel. 7e-8 at eps = 1e-9, 8.5e-6 at 1e-11), while the
regularisation error is linear in eps. The stored q̈ is therefore the polynomial (Richardson)
extrapolation to eps -> 0 of three constraintDynamics solves at eps = 3e-4, 1.5e-4, 7.5e-5.

Cross-checks run before writing (the script aborts if one fails; all numbers are printed):
  1. an own KKT solve from pin.crba, pin.nle, the frames' world-aligned Jacobians and their
     classical accelerations (pinocchio's lower-level routines, dense numpy LU) at eps = 1e-9 and
     1e-11 (no 1/eps round-off amplification: shows the O(eps) regularisation error alone);
  2. an independent NumPy Kane model of the point-mass mechanism (docs/dynamics.md §4, no inertia
     regularisation);
  3. raw constraintDynamics with eps = 1e-9 and 1e-11 (reported, not used);
  4. gravity compensation: tau = S^T g_pin (S the tree velocity per unit q̇) at q̇ = 0 gives q̈ ~ 0,
     and tau equals the Kane model's -Q_g;
  5. for `ideal`: the corrected paper model (docs/dynamics.md "The corrections", eqs. (11)-(14) with T1-T4 fixed).
The cart-space mass matrix stored per case is S^T M_pin S (the KKT reduction onto the
constraint-consistent velocities with zero link spin), extrapolated the same way (M is affine in
eps, so this is exact up to round-off).
"""

import json
import pathlib
import sys
import tomllib

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parent.parent
SAMPLES = ROOT / "crates/gantry-tau/src/robot/samples"
OUT = ROOT / "crates/gantry-tau/tests/data/dynamics_golden.json"
# Tiny inertia factors (times m L^2) for the point masses. Pinocchio's constraintDynamics factors
# the KKT system through M^-1 (Delassus operator J M^-1 J^T), so its round-off grows like u/EPS
# (measured below: ~1e-7 at 1e-9, ~1e-5 at 1e-11), while the model error is linear in EPS
# (exactly so for M, which is affine in the inertias). The golden q̈ is therefore the Richardson
# extrapolation to EPS -> 0 of three constraintDynamics solves at EPS_HI, EPS_HI/2, EPS_HI/4:
# q̈ = (8 q̈(e/4) - 6 q̈(e/2) + q̈(e)) / 3 with e = EPS_HI: error O(e^3) + O(u/e).
# EPS_HI = 3e-4 measured best (max rel. deviation from the Kane model: 9e-12 at 1e-3, 2e-12 at
# 3e-4, 2e-11 at 1e-4, 1e-10 at 1e-5). An optional first argument overrides it (for that study).
EPS_HI = float(sys.argv[1]) if len(sys.argv) > 1 else 3e-4
EPS = 1e-9  # for the raw (non-extrapolated) constraintDynamics comparison
EPS_CHECK = 1e-11
# Axial inertia factor of the links (about the link axis, times m L^2). An axisymmetric body whose
# COM is on the axis and whose only loads (tip constraint force, gravity at the COM) pass through the
# axis has a decoupled spin: I_a dw_z/dt = 0 (Euler), and with zero spin the axial inertia drops out
# of the equations exactly; a moderate value avoids six more nearly massless modes in M^-1.
AXIAL = 1e-2
SEED = 20070410
# Relative tolerance of the golden q̈ (max-norm of the error over max-norm of q̈); justified by the
# measured agreement of independent solutions printed by main() (10x margin enforced).
TOLERANCE = 1e-10


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def exp_so3(w):
    th = np.linalg.norm(w)
    K = skew(w)
    if th < 1e-12:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + np.sin(th) / th * K + (1 - np.cos(th)) / th**2 * K @ K


def rot_z_to(u):
    """The minimal rotation taking e_z to the unit vector u."""
    z = np.array([0.0, 0.0, 1.0])
    ax = np.cross(z, u)
    s, c = np.linalg.norm(ax), float(z @ u)
    if s < 1e-14:
        if c > 0:
            return np.eye(3)
        return np.diag([1.0, -1.0, -1.0])
    return exp_so3(ax / s * np.arctan2(s, c))


# ----------------------------------------------------------------------------------------------
# Robot description
# ----------------------------------------------------------------------------------------------
class Robot:
    def __init__(self, params):
        self.params = params
        self.o = [np.array(t["origin"], float) for t in params["tracks"]]
        self.u = [np.array(t["direction"], float) / np.linalg.norm(t["direction"]) for t in params["tracks"]]
        self.s = [float(t.get("scale", 1.0)) for t in params["tracks"]]
        self.c = [self.s[i] * self.u[i] for i in range(3)]
        self.mc = [float(t["cart_mass"]) for t in params["tracks"]]
        L = params["links"]
        self.chain = [int(l["chain"]) - 1 for l in L]
        self.e = [np.array(l["cart_joint"], float) for l in L]
        self.b = [np.array(l["plate_joint"], float) for l in L]
        self.L = [float(l["length"]) for l in L]
        self.ml = [float(l["mass"]) for l in L]
        p = params["plate"]
        self.mp = float(p["mass"])
        self.com = np.array(p.get("com", [0, 0, 0]), float)
        self.inertia = np.array(p["inertia"], float) if "inertia" in p else None
        self.tcp = np.array(p.get("tcp", [0, 0, 0]), float)
        self.g = np.array(params.get("gravity", [0.0, 0.0, -9.81]), float)

    def cart_point(self, t, qt):
        return self.o[t] + self.c[t] * qt

    def link_vectors(self, q, x, R):
        rho = [R @ self.b[k] for k in range(6)]
        delta = [x + rho[k] - self.cart_point(self.chain[k], q[self.chain[k]]) - self.e[k] for k in range(6)]
        return delta, rho

    def closure_matrix(self, delta, rho):
        return np.array([np.concatenate([delta[k], np.cross(rho[k], delta[k])]) for k in range(6)])

    def residuals(self, delta):
        return np.array([delta[k] @ delta[k] - self.L[k] ** 2 for k in range(6)])

    def forward(self, q, x0, R0=None):
        """Plate pose (x, R) for cart positions q: Newton on the six closures."""
        x, R = np.array(x0, float), (np.eye(3) if R0 is None else R0.copy())
        for _ in range(50):
            d, rho = self.link_vectors(q, x, R)
            r = self.residuals(d)
            if np.max(np.abs(r)) <= 1e-13:
                return x, R, np.max(np.abs(r))
            step = np.linalg.solve(self.closure_matrix(d, rho), -0.5 * r)
            x = x + step[:3]
            R = exp_so3(step[3:]) @ R
        raise RuntimeError(f"FK did not converge, residual {np.max(np.abs(r))}")

    def inverse(self, tcp):
        """q and plate pose putting the TCP at `tcp`: per-chain closed form (representative link,
        R = I, plate ahead of its cart), then Newton on the six closures for (q, R)."""
        q = np.zeros(3)
        for t in range(3):
            k = self.chain.index(t)
            d = tcp - self.tcp + self.b[k] - self.o[t] - self.e[k]
            cc, cd = self.c[t] @ self.c[t], self.c[t] @ d
            disc = cd**2 - cc * (d @ d - self.L[k] ** 2)
            q[t] = (cd - np.sqrt(disc)) / cc  # c.Δ = +sqrt(disc) > 0: ahead
        R = np.eye(3)
        for _ in range(50):
            x = tcp - R @ self.tcp
            d, rho = self.link_vectors(q, x, R)
            r = self.residuals(d)
            if np.max(np.abs(r)) <= 1e-13:
                return q, x, R
            Jm = np.zeros((6, 6))
            for k in range(6):
                t = self.chain[k]
                Jm[k, t] = -d[k] @ self.c[t]
                Jm[k, 3:] = np.cross(R @ (self.b[k] - self.tcp), d[k])
            step = np.linalg.solve(Jm, -0.5 * r)
            q = q + step[:3]
            R = exp_so3(step[3:]) @ R
        raise RuntimeError("IK did not converge")

    def twist(self, q, qd, x, R):
        d, rho = self.link_vectors(q, x, R)
        A = self.closure_matrix(d, rho)
        B = np.zeros((6, 3))
        for k in range(6):
            B[k, self.chain[k]] = d[k] @ self.c[self.chain[k]]
        vw = np.linalg.solve(A, B @ qd)
        return vw[:3], vw[3:], d, rho, A, B


# ----------------------------------------------------------------------------------------------
# Pinocchio model
# ----------------------------------------------------------------------------------------------
class PinModel:
    def __init__(self, rob, eps, axial=None):
        self.rob = rob
        m = pin.Model()
        m.gravity = pin.Motion(rob.g, np.zeros(3))
        self.cart_j, self.link_j = [0] * 3, [0] * 6
        for t in range(3):  # depth first: cart, then its links
            jid = m.addJoint(0, pin.JointModelPrismaticUnaligned(rob.u[t]), pin.SE3(np.eye(3), rob.o[t]), f"cart{t}")
            Lr = max(rob.L)
            m.appendBodyToJoint(jid, pin.Inertia(rob.mc[t], np.zeros(3), eps * rob.mc[t] * Lr**2 * np.eye(3)), pin.SE3.Identity())
            self.cart_j[t] = jid
            for k in range(6):
                if rob.chain[k] != t:
                    continue
                lj = m.addJoint(jid, pin.JointModelSpherical(), pin.SE3(np.eye(3), rob.e[k]), f"link{k}")
                mk, Lk = rob.ml[k], rob.L[k]
                ia = AXIAL if axial is None else axial
                Ik = mk * Lk**2 * np.diag([eps, eps, ia])
                m.appendBodyToJoint(lj, pin.Inertia(mk, np.array([0, 0, Lk / 2]), Ik), pin.SE3.Identity())
                self.link_j[k] = lj
        pj = m.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "plate")
        Ip = rob.inertia if rob.inertia is not None else eps * rob.mp * np.eye(3)
        m.appendBodyToJoint(pj, pin.Inertia(rob.mp, rob.com, Ip), pin.SE3.Identity())
        self.plate_j = pj
        # frames for the own-KKT cross-check
        self.tip_f, self.pj_f = [], []
        for k in range(6):
            self.tip_f.append(m.addFrame(pin.Frame(f"tip{k}", self.link_j[k], 0, pin.SE3(np.eye(3), np.array([0, 0, rob.L[k]])), pin.FrameType.OP_FRAME)))
            self.pj_f.append(m.addFrame(pin.Frame(f"pj{k}", pj, 0, pin.SE3(np.eye(3), rob.b[k]), pin.FrameType.OP_FRAME)))
        self.model = m
        self.data = m.createData()
        self.cms = pin.StdVec_RigidConstraintModel()
        for k in range(6):
            self.cms.append(pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, m, self.link_j[k], pin.SE3(np.eye(3), np.array([0, 0, rob.L[k]])),
                                                     pj, pin.SE3(np.eye(3), rob.b[k]), pin.ReferenceFrame.LOCAL))
        self.cds = pin.StdVec_RigidConstraintData()
        for cm in self.cms:
            self.cds.append(cm.createData())
        pin.initConstraintDynamics(m, self.data, self.cms, self.cds)

    def state(self, q, qd, x, R):
        """Tree configuration and velocity consistent with cart q, q̇ and plate pose (x, R)."""
        rob, m = self.rob, self.model
        v_lin, w, d, rho, _, _ = rob.twist(q, qd, x, R)
        qp, vp = np.zeros(m.nq), np.zeros(m.nv)
        for t in range(3):
            j = m.joints[self.cart_j[t]]
            qp[j.idx_q] = rob.s[t] * q[t]
            vp[j.idx_v] = rob.s[t] * qd[t]
        for k in range(6):
            t = rob.chain[k]
            Rk = rot_z_to(d[k] / rob.L[k])
            dd = v_lin + np.cross(w, rho[k]) - rob.c[t] * qd[t]
            wk = np.cross(d[k], dd) / rob.L[k] ** 2
            j = m.joints[self.link_j[k]]
            qp[j.idx_q:j.idx_q + 4] = pin.Quaternion(Rk).coeffs()
            vp[j.idx_v:j.idx_v + 3] = Rk.T @ wk
        j = m.joints[self.plate_j]
        qp[j.idx_q:j.idx_q + 3] = x
        qp[j.idx_q + 3:j.idx_q + 7] = pin.Quaternion(R).coeffs()
        vp[j.idx_v:j.idx_v + 3] = R.T @ v_lin
        vp[j.idx_v + 3:j.idx_v + 6] = R.T @ w
        return qp, vp

    def tau_tree(self, tau):
        f = np.zeros(self.model.nv)
        for t in range(3):
            f[self.model.joints[self.cart_j[t]].idx_v] = tau[t] / self.rob.s[t]
        return f

    def cart_acc(self, a):
        return np.array([a[self.model.joints[self.cart_j[t]].idx_v] / self.rob.s[t] for t in range(3)])

    def check_closure(self, qp):
        pin.framesForwardKinematics(self.model, self.data, qp)
        return max(np.linalg.norm(self.data.oMf[self.tip_f[k]].translation - self.data.oMf[self.pj_f[k]].translation) for k in range(6))

    def forward_dynamics(self, qp, vp, tau):
        a = pin.constraintDynamics(self.model, self.data, qp, vp, self.tau_tree(tau), self.cms, self.cds)
        return self.cart_acc(a), a

    def own_kkt(self, qp, vp, tau):
        """KKT from crba, nle, world-aligned frame Jacobians and classical frame accelerations."""
        m, d = self.model, self.data
        M = pin.crba(m, d, qp)
        M = np.triu(M) + np.triu(M, 1).T
        b = pin.nle(m, d, qp, vp)
        pin.forwardKinematics(m, d, qp, vp, np.zeros(m.nv))
        pin.updateFramePlacements(m, d)
        pin.computeJointJacobians(m, d, qp)
        J, gam = np.zeros((18, m.nv)), np.zeros(18)
        W = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for k in range(6):
            J1 = pin.getFrameJacobian(m, d, self.tip_f[k], W)[:3]
            J2 = pin.getFrameJacobian(m, d, self.pj_f[k], W)[:3]
            a1 = pin.getFrameClassicalAcceleration(m, d, self.tip_f[k], W).linear
            a2 = pin.getFrameClassicalAcceleration(m, d, self.pj_f[k], W).linear
            J[3 * k:3 * k + 3] = J2 - J1
            gam[3 * k:3 * k + 3] = a2 - a1
        n = m.nv
        K = np.block([[M, J.T], [J, np.zeros((18, 18))]])
        sol = np.linalg.solve(K, np.concatenate([self.tau_tree(tau) - b, -gam]))
        return self.cart_acc(sol[:n]), M, J

    def velocity_basis(self, q, x, R):
        """S: tree velocity per unit cart velocity (constraint-consistent, zero link spin)."""
        S = np.zeros((self.model.nv, 3))
        for i in range(3):
            _, S[:, i] = self.state(q, np.eye(3)[i], x, R)
        return S


# ----------------------------------------------------------------------------------------------
# Independent NumPy Kane model (docs/dynamics.md §4)
# ----------------------------------------------------------------------------------------------
def kane(rob, q, qd, x, R):
    v, w, d, rho, A, B = rob.twist(q, qd, x, R)
    T = np.linalg.solve(A, B)
    Tv, Tw = T[:3], T[3:]
    gam = np.array([-(lambda dd: dd @ dd)(v + np.cross(w, rho[k]) - rob.c[rob.chain[k]] * qd[rob.chain[k]])
                    - d[k] @ np.cross(w, np.cross(w, rho[k])) for k in range(6)])
    sig = np.linalg.solve(A, gam)
    sv, sw = sig[:3], sig[3:]
    M, h, Qg = np.zeros((3, 3)), np.zeros(3), np.zeros(3)

    def add(m, Jp, sp):
        nonlocal M, h, Qg
        M += m * Jp.T @ Jp
        h += m * Jp.T @ sp
        Qg += m * Jp.T @ rob.g

    for t in range(3):
        Jc = np.zeros((3, 3))
        Jc[:, t] = rob.c[t]
        add(rob.mc[t], Jc, np.zeros(3))
    for k in range(6):
        t = rob.chain[k]
        Jc = np.zeros((3, 3))
        Jc[:, t] = rob.c[t]
        JB = Tv - skew(rho[k]) @ Tw
        sB = sv - skew(rho[k]) @ sw + np.cross(w, np.cross(w, rho[k]))
        add(rob.ml[k], 0.5 * (Jc + JB), 0.5 * sB)
    rg = R @ rob.com
    add(rob.mp, Tv - skew(rg) @ Tw, sv - skew(rg) @ sw + np.cross(w, np.cross(w, rg)))
    if rob.inertia is not None:
        Iw = R @ rob.inertia @ R.T
        M += Tw.T @ Iw @ Tw
        h += Tw.T @ (Iw @ sw + np.cross(w, Iw @ w))
    return M, h, Qg


# ----------------------------------------------------------------------------------------------
# Corrected paper model (docs/dynamics.md "The corrections"), ideal robot only
# ----------------------------------------------------------------------------------------------
def paper_forward(rob, q, qd, tau, x, R):
    reps = [rob.chain.index(t) for t in range(3)]
    tcp = x + R @ rob.tcp
    D = np.array([tcp - (rob.o[t] + rob.e[reps[t]] - rob.b[reps[t]] + rob.tcp) - rob.c[t] * q[t] for t in range(3)])
    J = np.linalg.solve(D, np.diag(D[:, 0]))  # (14): ẋ = J q̇
    xd = J @ qd
    w = np.array([(xd[0] - qd[i]) ** 2 + xd[1] ** 2 + xd[2] ** 2 for i in range(3)])
    ma = [sum(rob.ml[k] for k in range(6) if rob.chain[k] == t) for t in range(3)]
    mc, mp, g = rob.mc, rob.mp, -rob.g[2]
    ry, rz = D[:, 1] / D[:, 0], D[:, 2] / D[:, 0]
    M1 = np.array([[mc[i] + ma[i] / 2 for i in range(3)],
                   [ry[i] * (mc[i] + ma[i] / 4) for i in range(3)],
                   [rz[i] * (mc[i] + ma[i] / 4) for i in range(3)]])
    S = sum(ma)
    M2 = np.array([[mp + S / 2, 0, 0],
                   [sum(ma[i] * ry[i] / 4 for i in range(3)), mp + S / 4, 0],
                   [sum(ma[i] * rz[i] / 4 for i in range(3)), 0, mp + S / 4]])
    G = g * np.array([0.0, 0.0, mp + S / 2])
    JiT = np.vstack([np.ones(3), ry, rz])  # (12), T4 fixed
    # J^{-T} tau = M1 q̈ + M2 (J q̈ - D^{-1} w) + G  (11), (13)
    rhs = JiT @ tau - G + M2 @ np.linalg.solve(D, w)
    return np.linalg.solve(M1 + M2 @ J, rhs)


# ----------------------------------------------------------------------------------------------
def relerr(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


def richardson(fa, fb, fc):
    """Polynomial extrapolation to EPS -> 0 from f(e), f(e/2), f(e/4) (error O(e^3))."""
    return (8 * fc - 6 * fb + fa) / 3


def main():
    rng = np.random.default_rng(SEED)
    load = lambda name: tomllib.loads((SAMPLES / f"{name}.toml").read_text())
    sec = (SAMPLES / "sec2d-test.toml").read_text()
    mod_toml = sec.replace('name = "sec2d-test"', 'name = "sec2d-test-inertia"').replace(
        'description = "Sec. II-D test robot:',
        'description = "sec2d-test with a plate inertia tensor and a COM offset (golden dynamics);').replace(
        "com = [0.0, 0.0, 0.0]",
        "com = [0.02, -0.01, 0.03]\ninertia = [[0.3, 0.01, 0.0], [0.01, 0.2, 0.0], [0.0, 0.0, 0.4]]")
    mod_toml = "# Modified by tools/golden_dynamics.py: plate com and inertia added.\n" + mod_toml
    assert "inertia = [[0.3" in mod_toml and "sec2d-test-inertia" in mod_toml
    sets = [("sec2d-test", {"robot": "sec2d-test"}, load("sec2d-test"), 14),
            ("sec2d-test-inertia", {"robot_toml": mod_toml}, tomllib.loads(mod_toml), 6),
            ("ideal", {"robot": "ideal"}, load("ideal"), 6),
            ("lth-prototype", {"robot": "lth-prototype"}, load("lth-prototype"), 4)]  # track scales != 1
    cases = []
    st = {}
    qdd_min = np.inf

    def stat(name, val):
        st[name] = max(st.get(name, 0.0), float(val))

    for label, key, params, n in sets:
        rob = Robot(params)
        pa, pb, pc = PinModel(rob, EPS_HI), PinModel(rob, EPS_HI / 2), PinModel(rob, EPS_HI / 4)
        p9, p11 = PinModel(rob, EPS), PinModel(rob, EPS_CHECK)
        for _ in range(n):
            tcp = np.array([rng.uniform(0.2, 1.3), rng.uniform(2.1, 2.5), rng.uniform(-0.9, -0.5)])
            q, x, R = rob.inverse(tcp)
            # FK from a cold start (R = I, position 5 cm off) must give back the same pose
            xf, Rf, res = rob.forward(q, x + np.array([0.05, -0.03, 0.04]))
            stat("fk_residual_m2", res)
            stat("fk_vs_ik", max(np.max(np.abs(xf - x)), np.max(np.abs(Rf - R))))
            stat("tilt_deg", np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))))
            qd = rng.uniform(-0.5, 0.5, 3)
            tau = rng.uniform(-200, 200, 3)
            qp, vp = pa.state(q, qd, x, R)
            stat("tree_closure_m", pa.check_closure(qp))
            qdd_a, _ = pa.forward_dynamics(qp, vp, tau)
            qdd_b, _ = pb.forward_dynamics(qp, vp, tau)
            qdd_c, _ = pc.forward_dynamics(qp, vp, tau)
            qdd = richardson(qdd_a, qdd_b, qdd_c)  # golden value (EPS -> 0)
            # raw constraintDynamics at EPS = 1e-9 and 1e-11
            qdd_9, _ = p9.forward_dynamics(qp, vp, tau)
            qdd_11, _ = p11.forward_dynamics(qp, vp, tau)
            stat("raw_cd_1e-9_vs_gold", relerr(qdd_9, qdd))
            stat("raw_cd_1e-11_vs_gold", relerr(qdd_11, qdd))
            stat("raw_cd_1e-9_vs_1e-11", relerr(qdd_11, qdd_9))
            # own KKT (numpy LU) at 1e-9 and 1e-11: model error O(EPS), no 1/EPS round-off
            kkt_9, M9, Jc = p9.own_kkt(qp, vp, tau)
            kkt_11, _, _ = p11.own_kkt(qp, vp, tau)
            stat("own_kkt_1e-9_vs_gold", relerr(kkt_9, qdd))
            stat("own_kkt_1e-11_vs_gold", relerr(kkt_11, qdd))
            stat("own_kkt_1e-9_vs_1e-11", relerr(kkt_11, kkt_9))
            # independent NumPy Kane model
            Mk, hk, Qk = kane(rob, q, qd, x, R)
            qdd_kane = np.linalg.solve(Mk, tau + Qk - hk)
            stat("kane_vs_gold", relerr(qdd_kane, qdd))
            stat("own_kkt_1e-11_vs_kane", relerr(kkt_11, qdd_kane))
            stat("richardson1_vs_kane", relerr(2 * qdd_b - qdd_a, qdd_kane))
            # cart-space mass matrix S^T M S, Richardson (M is affine in EPS: exact up to round-off)
            S = pa.velocity_basis(q, x, R)
            stat("JS_nullspace", np.max(np.abs(Jc @ S)))
            sym = lambda A: np.triu(A) + np.triu(A, 1).T
            Mc = S.T @ richardson(*(sym(pin.crba(p.model, p.data, qp)) for p in (pa, pb, pc))) @ S
            Mc = 0.5 * (Mc + Mc.T)
            stat("mass_vs_kane", np.max(np.abs(Mc - Mk)) / np.max(np.abs(Mk)))
            # kinetic energy of the tree state (pinocchio) against 1/2 q̇^T M q̇
            ke = richardson(*(pin.computeKineticEnergy(p.model, p.data, qp, vp) for p in (pa, pb, pc)))
            stat("kinetic_energy_rel", abs(ke - 0.5 * qd @ Mc @ qd) / ke)
            stat("mass_1e-9_vs_kane", np.max(np.abs(S.T @ M9 @ S - Mk)) / np.max(np.abs(Mk)))
            # gravity compensation: tau_g = S^T g_tree at q̇ = 0 must give q̈ ~ 0
            gt = pin.computeGeneralizedGravity(pa.model, pa.data, qp)
            tau_g = S.T @ gt
            stat("grav_tau_vs_kane_N", np.max(np.abs(tau_g + Qk)))
            z = np.zeros(pa.model.nv)
            qg = richardson(*(p.forward_dynamics(qp, z, tau_g)[0] for p in (pa, pb, pc)))
            stat("grav_comp_qdd_m_s2", np.max(np.abs(qg)))
            stat("grav_comp_qdd_raw_1e-9", np.max(np.abs(p9.forward_dynamics(qp, z, tau_g)[0])))
            qdd_min = min(qdd_min, np.max(np.abs(qdd)))
            if label == "ideal":
                qdd_p = paper_forward(rob, q, qd, tau, x, R)
                stat("paper_vs_gold_ideal", relerr(qdd_p, qdd))
            case = dict(key)
            case.update(q=q.tolist(), qd=qd.tolist(), tau=tau.tolist(), qdd=qdd.tolist(),
                        plate_position=x.tolist(), plate_rotation=R.tolist(), mass_matrix=Mc.tolist())
            cases.append(case)
    for k, v in st.items():
        print(f"{k:26s} {v:.3e}")
    print(f"{'min_case_qdd_inf':26s} {qdd_min:.3e}")
    tol = TOLERANCE
    checks = {"kane_vs_gold": tol / 10, "own_kkt_1e-11_vs_gold": tol / 10, "mass_vs_kane": tol / 10,
              "paper_vs_gold_ideal": tol / 10, "grav_comp_qdd_m_s2": 1e-10, "grav_tau_vs_kane_N": 1e-9,
              "tree_closure_m": 1e-12, "kinetic_energy_rel": 1e-12, "fk_vs_ik": 1e-10, "fk_residual_m2": 1e-13, "JS_nullspace": 1e-12}
    bad = {k: st[k] for k, lim in checks.items() if not st[k] <= lim}
    if bad:
        sys.exit(f"sanity checks failed: {bad}")
    doc = {"engine": f"pinocchio {pin.__version__} constraintDynamics (CONTACT_3D LOCAL, link tip -> plate joint; "
                     f"Baumgarte 0, proximal mu 0, 1 iteration = direct KKT; point-mass inertia eps*m*L^2, "
                     f"polynomial (Richardson) extrapolation to eps -> 0 from eps = {EPS_HI:g}, {EPS_HI / 2:g}, "
                     f"{EPS_HI / 4:g}; cart-space mass matrix = S^T crba S)",
           "generator": "tools/golden_dynamics.py",
           "tolerance_rel": tol,
           "cases": cases}
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {len(cases)} cases to {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
