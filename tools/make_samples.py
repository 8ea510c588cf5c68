"""Writes the embedded sample robot files crates/gantry-tau/src/robot/samples/*.toml.

Not run in CI (the files are committed). Usage: python3 tools/make_samples.py
Derivation: plate joints b_k are an assumed layout; cart joints e_k = b_k - b_rep (rep = first link
of the cluster), so clusters are parallelograms; track origin o_i = a_i + b_rep (TCP at the plate
origin), which reproduces the combined offsets a_i = o_i + e_rep - b_rep of Table I exactly.
"""
import math, pathlib

OUT = pathlib.Path(__file__).resolve().parent.parent / "crates/gantry-tau/src/robot/samples"
H = 0.15 * math.sqrt(3.0)  # height of an equilateral triangle of 0.3 m sides
B = [(0.0, 0.2, 0.0),
     (0.0, -0.15, 0.15), (0.0, 0.15, 0.15),
     (0.0, -0.15, -0.15), (0.0, 0.15, -0.15), (0.0, 0.0, -0.15 - H)]
CHAIN = [0, 1, 1, 2, 2, 2]
REP = [0, 1, 3]
RHO_LIN = 1600 * math.pi * (0.025**2 - 0.0225**2)  # kg/m, carbon tube 50 mm OD, 2.5 mm wall

NONPAR = dict(L=[2.0608, 2.0633, 2.0611],
              a=[(-1.8089, 3.5093, 0.0038717), (-1.8656, 2.2456, 0.20735), (-1.8086, 3.2774, -1.4434)],
              c=[(0.99935, -0.029265, -0.0021529), (0.99901, -0.026378, -0.0044864), (0.99966, -0.029618, -0.0013514)])
PAR = dict(L=[2.0613, 2.0662, 2.0632],
           a=[(-1.8093, 3.5095, 0.0040631), (-1.8688, 2.2455, 0.20754), (-1.8109, 3.2774, -1.4436)],
           c=[(1.0, 0.0, 0.0)] * 3)

COMMON = """#  * plate joints b_k (plate frame): an assumed layout in the plate's y-z plane, across the links:
#    cluster 1 one joint; cluster 2 a pair 0.3 m apart along y; cluster 3 an equilateral
#    triangle of 0.3 m sides; the TCP is the plate-frame origin;
#  * clusters are exact parallelograms: cart joint e_k = b_k - b_rep (rep = first link of the
#    cluster), so the plate orientation is constant (identity);
#  * track origin o_i = a_i + b_rep, which gives a_i = o_i + e_rep - b_rep + tcp as in Table I;
#  * carts 20 kg, plate 10 kg (paper, Sec. III-B), plate a point mass at the TCP; links:
#    carbon-fibre tubes, 50 mm OD, 2.5 mm wall, 1600 kg/m^3 -> 0.5969 kg/m, point mass at the midpoint;
#  * strokes: 4.5 m tracks, q in [-1.0, 3.5] m;
#  * assembly: the plate ahead of its carts along the tracks (c_i . Delta_i > 0), FK solution with
#    det[Delta_1; Delta_2; Delta_3] > 0.
# Written by tools/make_samples.py.
"""

HEADERS = {
    "lth-prototype": ("LTH Gantry-Tau prototype consistent with Table I (nonparallel column); assumptions in the file header",
"""# Gantry-Tau robot file: the LTH prototype, consistent with Table I (nonparallel column) of
# Dressler, Robertsson, Johansson, ICRA 2007. SI units: metres, kilograms, seconds.
#
# World frame = the laser tracker's frame of Table I (z up). Table I fixes per chain only L_i,
# the combined offset a_i = (-d_x, Y0 - d_y, Z0 - d_z) and c_i; everything else is assumed:
#  * c_i is not a unit vector in Table I: |c_i| is kept as the track scale (encoder error):
#    direction = c_i / |c_i|, scale = |c_i|, so this file's chain model reproduces Table I exactly;
"""),
    "ideal": ("Ideal Gantry-Tau: Table I parallel column, tracks parallel to x, parallelogram clusters",
"""# Gantry-Tau robot file: the ideal robot. Table I (parallel column) of Dressler, Robertsson,
# Johansson, ICRA 2007, with all tracks exactly parallel to the world x axis, scale 1.
# SI units: metres, kilograms, seconds. It satisfies every assumption of the paper's models
# (1)-(2) and (11)-(14). Assumed:
"""),
    "sec2d-test": ("Sec. II-D test robot: ideal robot, tracks 1/2 turned +1/-1 deg about z, links[2] +5 mm, links[5] -5 mm",
"""# Gantry-Tau robot file: the test robot of Sec. II-D of Dressler, Robertsson, Johansson, ICRA 2007.
# SI units: metres, kilograms, seconds.
#
# The ideal robot (ideal.toml) with
#  * track 1 turned +1 deg and track 2 turned -1 deg about the world z axis through the track
#    origin; each cart turns with its track, so its cart-side joint offsets e_k turn too;
#  * the second link of cluster 2 (links[2]) 5 mm too long, the third link of cluster 3
#    (links[5]) 5 mm too short (link masses follow the lengths at 0.5969 kg/m).
# The turned cart of track 2 and the length errors twist clusters 2 and 3: the plate orientation
# changes over the workspace, so only the general model describes this robot exactly.
# The ideal robot's assumptions:
"""),
}


def sub(u, v): return tuple(x - y for x, y in zip(u, v))
def add(u, v): return tuple(x + y for x, y in zip(u, v))
def norm(u): return math.sqrt(sum(x * x for x in u))
def rotz(v, deg):
    if deg == 0:
        return tuple(v)
    t = math.radians(deg); c, s = math.cos(t), math.sin(t)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])
def fmt(v): return "[" + ", ".join(repr(round(x, 15) + 0.0) for x in v) + "]"


def write(name, m, rot=(0, 0, 0), dl=(0,) * 6):
    desc, head = HEADERS[name]
    lines = [head + COMMON, f'name = "{name}"', f'description = "{desc}"', "gravity = [0.0, 0.0, -9.81]", ""]
    for i in range(3):
        c = rotz(m['c'][i], rot[i])
        s = norm(c)
        lines += ["[[tracks]]", f"origin = {fmt(add(m['a'][i], B[REP[i]]))}",
                  f"direction = {fmt(tuple(x / s for x in c))}", f"scale = {s!r}",
                  "stroke = [-1.0, 3.5]", "cart_mass = 20.0", ""]
    for k in range(6):
        i = CHAIN[k]
        e = rotz(sub(B[k], B[REP[i]]), rot[i])
        L = round(m['L'][i] + dl[k], 12)
        lines += ["[[links]]", f"chain = {i + 1}", f"cart_joint = {fmt(e)}", f"plate_joint = {fmt(B[k])}",
                  f"length = {L!r}", f"mass = {RHO_LIN * L!r}", ""]
    lines += ["[plate]", "mass = 10.0", "com = [0.0, 0.0, 0.0]", "tcp = [0.0, 0.0, 0.0]", "",
              "[assembly]", 'ik_branch = ["ahead", "ahead", "ahead"]', 'fk_solution = "positive"', ""]
    (OUT / f"{name}.toml").write_text("\n".join(lines))


write("lth-prototype", NONPAR)
write("ideal", PAR)
write("sec2d-test", PAR, rot=(1.0, -1.0, 0.0), dl=(0, 0, 0.005, 0, 0, -0.005))


# ---------------------------------------------------------------------------------------------
# The linear delta (2-2-2): three vertical towers, a parallelogram pair of rods per carriage.
DELTA_ANGLES = (210.0, 330.0, 90.0)  # tower angles A, B, C about z (Klipper's defaults), deg
DELTA_RADIUS = 0.135     # horizontal carriage-joint-centre to effector-joint-centre distance, m
DELTA_ARM = 0.27         # rod length (ball centre to ball centre), m
DELTA_EFFECTOR = 0.03    # horizontal distance of each effector joint-pair centre from the nozzle, m
DELTA_JOINT_Z = 0.02     # height of the effector joints above the nozzle, m
DELTA_HALF_PAIR = 0.025  # half the spacing of a rod pair, m
DELTA_STROKE = (0.05, 0.65)  # carriage travel along the tower, m (endstops at the top)
DELTA_ROD_MASS = 0.015   # carbon rod with two ball cups, kg
DELTA_HEADER = """# Robot file: a linear delta (2-2-2 layout), printer-sized. SI units: metres, kilograms, seconds.
#
# The same mechanism as the Gantry-Tau with another assignment of the six links to the three carts:
# three vertical towers at 210, 330 and 90 deg about z (Klipper's towers A, B, C), each carriage
# carrying a parallelogram pair of rods to the effector. World frame: z up along the towers, the
# origin on the bed at the centre of the towers; the plate frame's origin is the nozzle (the TCP).
#  * delta radius R = 0.135 m (horizontal distance from a carriage's joint-pair centre to the
#    effector's joint-pair centre), rods L = 0.27 m, rod pairs 0.05 m apart (horizontal,
#    perpendicular to the tower's radial direction);
#  * effector joint-pair centres 0.03 m from the nozzle's axis and 0.02 m above the nozzle;
#  * track i: origin o_i = the carriage joint-pair centre at q_i = 0, at horizontal radius
#    R + 0.03 m, z = 0; direction +z, scale 1; q in [0.05, 0.65] m (a 0.6 m rail);
#  * carriages 0.15 kg, rods 0.015 kg (a point mass at the midpoint), effector 0.1 kg at the TCP;
#  * assembly: the effector below its carriages (c_i . Delta_i < 0: "behind"), FK solution with
#    the sign of det[Delta_1; Delta_2; Delta_3] of the effector below the carriage plane.
# The nozzle on the bed at the centre (x = 0) puts every carriage at q = 0.02 + sqrt(L^2 - R^2).
# Written by tools/make_samples.py.
"""


def write_delta():
    name = "linear-delta"
    desc = "Linear delta (2-2-2): printer-sized, towers at 210/330/90 deg, R = 0.135 m, L = 0.27 m"
    lines = [DELTA_HEADER, f'name = "{name}"', f'description = "{desc}"', "gravity = [0.0, 0.0, -9.81]", ""]
    deltas = []
    for i, ang in enumerate(DELTA_ANGLES):
        t = math.radians(ang)
        radial = (math.cos(t), math.sin(t), 0.0)
        r = DELTA_RADIUS + DELTA_EFFECTOR
        lines += ["[[tracks]]", f"origin = {fmt(tuple(r * x for x in radial))}",
                  "direction = [0.0, 0.0, 1.0]", "scale = 1.0",
                  f"stroke = {fmt(DELTA_STROKE)}", "cart_mass = 0.15", ""]
        # Delta_i at the centre, nozzle on the bed: effector joint minus carriage joint.
        h = DELTA_JOINT_Z + math.sqrt(DELTA_ARM ** 2 - DELTA_RADIUS ** 2)
        deltas.append((-DELTA_RADIUS * radial[0], -DELTA_RADIUS * radial[1], DELTA_JOINT_Z - h))
    for i, ang in enumerate(DELTA_ANGLES):
        t = math.radians(ang)
        radial = (math.cos(t), math.sin(t), 0.0)
        tangent = (-math.sin(t), math.cos(t), 0.0)
        for side in (-1.0, 1.0):
            e = tuple(side * DELTA_HALF_PAIR * x for x in tangent)
            b = tuple(DELTA_EFFECTOR * radial[j] + side * DELTA_HALF_PAIR * tangent[j] for j in range(2)) + (DELTA_JOINT_Z,)
            lines += ["[[links]]", f"chain = {i + 1}", f"cart_joint = {fmt(e)}", f"plate_joint = {fmt(b)}",
                      f"length = {DELTA_ARM!r}", f"mass = {DELTA_ROD_MASS!r}", ""]
    d = deltas
    det = (d[0][0] * (d[1][1] * d[2][2] - d[1][2] * d[2][1])
           - d[0][1] * (d[1][0] * d[2][2] - d[1][2] * d[2][0])
           + d[0][2] * (d[1][0] * d[2][1] - d[1][1] * d[2][0]))
    sol = "positive" if det > 0 else "negative"
    lines += ["[plate]", "mass = 0.1", "com = [0.0, 0.0, 0.0]", "tcp = [0.0, 0.0, 0.0]", "",
              "[assembly]", 'ik_branch = ["behind", "behind", "behind"]', f'fk_solution = "{sol}"', ""]
    (OUT / f"{name}.toml").write_text("\n".join(lines))


write_delta()
