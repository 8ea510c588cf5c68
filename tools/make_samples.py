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
