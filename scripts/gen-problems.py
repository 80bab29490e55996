#!/usr/bin/env python3
"""Generate the example problem files in problems/ (thesis Secs. 2.5 and 3.5) and check them.

    python3 scripts/gen-problems.py            # (re)write every file in problems/
    python3 scripts/gen-problems.py --check    # parse every problems/*.toml with tomllib and check it
    python3 scripts/gen-problems.py --cam N    # print a cam problem with N_t = N on stdout

Standard library only (python3 >= 3.11 for tomllib). Every number and its source is explained in
problems/README.md; the comments here only say what is computed.
"""
import math
import os
import sys
import tomllib

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "problems")


# ----------------------------------------------------------------------------- small geometry
def rot(a, v):
    c, s = math.cos(a), math.sin(a)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1])


def ngon(n, r, a0):
    """Regular n-gon, circumradius r, first vertex at angle a0, counter-clockwise."""
    return [(r * math.cos(a0 + 2 * math.pi * j / n), r * math.sin(a0 + 2 * math.pi * j / n)) for j in range(n)]


def lerp(a, b, t):
    return ((1 - t) * a[0] + t * b[0], (1 - t) * a[1] + t * b[1])


def unit(v):
    n = math.hypot(v[0], v[1])
    return (v[0] / n, v[1] / n)


# ----------------------------------------------------------------------------- TOML writing
def f(x):
    """A float in TOML (shortest round-trip repr; always with a '.' or exponent)."""
    x = float(x)
    if x == 0.0:
        x = 0.0  # no "-0.0"
    r = repr(x)
    if "e" not in r and "." not in r and "inf" not in r and "nan" not in r:
        r += ".0"
    return r


def vec(v):
    return "[" + ", ".join(f(x) for x in v) + "]"


def poly(p):
    return "[" + ", ".join(vec(v) for v in p) + "]"


def contact_problem(name, header_comment, dofs, start, steps, obstacles=(), cost=(), max_speed=None,
                    max_turn_rate=None, solver=None):
    """steps: list of dicts with keys object (or None to repeat), pose, h (optional), contacts [(point, tangent)]."""
    out = []
    for line in header_comment.strip().splitlines():
        out.append("# " + line if line else "#")
    out.append('kind = "contact"')
    out.append(f'name = "{name}"')
    out.append("")
    out.append("[effector]")
    out.append("dofs = [" + ", ".join(f'"{d}"' for d in dofs) + "]")
    out.append("start = " + vec(start))
    out.append("fix_start = true")
    if max_speed is not None:
        out.append("max_speed = " + f(max_speed))
    if max_turn_rate is not None:
        out.append("max_turn_rate = " + f(max_turn_rate))
    for k, st in enumerate(steps):
        out.append("")
        out.append(f"[[steps]]  # k = {k}")
        if st.get("object") is not None:
            out.append("object = " + poly(st["object"]))
        out.append("pose = " + vec(st["pose"]))
        if k > 0 and st.get("h", 1.0) != 1.0:
            out.append("h = " + f(st["h"]))
        cs = ", ".join("{ point = " + vec(p) + ", tangent = " + vec(t) + " }" for p, t in st["contacts"])
        out.append("contacts = [" + cs + "]")
    for ob in obstacles:
        out.append("")
        out.append("[[obstacles]]")
        out.append("polygon = " + poly(ob))
    for c in cost:
        out.append("")
        out.append("[[cost]]")
        for key, val in c.items():
            if isinstance(val, str):
                out.append(f'{key} = "{val}"')
            elif isinstance(val, list) and val and isinstance(val[0], int):
                out.append(f"{key} = [" + ", ".join(str(i) for i in val) + "]")
            elif isinstance(val, (list, tuple)):
                out.append(f"{key} = " + vec(val))
            else:
                out.append(f"{key} = " + f(val))
    if solver:
        out.append("")
        out.append("[solver]")
        for key, val in solver.items():
            if key == "initial_guess":
                out.append("initial_guess = [")
                for p in val:
                    out.append("  " + vec(p) + ",")
                out.append("]")
            elif isinstance(val, str):
                out.append(f'{key} = "{val}"')
            elif isinstance(val, int):
                out.append(f"{key} = {val}")
            else:
                out.append(f"{key} = " + f(val))
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------------------- Chapter 2
CAM_ALPHA = math.radians(15.0)  # contact angle alpha (README: "Rock-climbing cam")
CAM_X0, CAM_X1 = 1.0, 1.6       # wall distance from the pivot, first and last step
CAM_WALL = [(0.0, -1.0), (0.5, -1.0), (0.5, 1.0), (0.0, 1.0)]  # wall, object frame; contact edge x = 0


def cam_theta_exact(x):
    """Analytic effector angle when the wall is at distance x (README, Eq. cam-theta)."""
    return math.log(x / CAM_X0) / math.tan(CAM_ALPHA)


def cam(nt):
    steps = []
    for k in range(nt + 1):
        x = CAM_X0 + (CAM_X1 - CAM_X0) * k / nt
        # contact on the wall's left edge (object x = 0), below the pivot's horizontal by alpha
        steps.append({
            "object": CAM_WALL if k == 0 else None,
            "pose": (x, 0.0, 0.0),
            "contacts": [((0.0, -x * math.tan(CAM_ALPHA)), (0.0, -1.0))],
        })
    hdr = f"""Rock-climbing cam, thesis Sec. 2.5.1 (Fig. 2-1, Fig. 2-5), N_t = {nt}. Generated by scripts/gen-problems.py.
Pure rotation about the pivot at the world origin (dofs = theta). A vertical wall (its left edge is the
contact edge) translates from x = {CAM_X0} to x = {CAM_X1}; the contact is where the ray from the pivot at
-alpha = -15 deg below the horizontal meets the wall. Exact solution: a logarithmic spiral, see
problems/README.md (theta_E = ln(x / x0) / tan(alpha))."""
    return contact_problem("rock-climbing cam", hdr, ["theta"], (0.0, 0.0, 0.0), steps)


SQ = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]


def square_slide(nt=20):
    steps = []
    for k in range(nt + 1):
        u = k / nt
        c0 = lerp(SQ[1], SQ[0], u)  # bottom-right -> bottom-left along the bottom edge
        c1 = lerp(SQ[0], SQ[3], u)  # bottom-left -> top-left along the left edge
        steps.append({"object": SQ if k == 0 else None, "pose": (0.0, 0.0, 0.0),
                      "contacts": [(c0, (-1.0, 0.0)), (c1, (0.0, 1.0))]})
    hdr = """Square slide, thesis Sec. 2.5.2 (Fig. 2-6), cost J_d. Generated by scripts/gen-problems.py.
Stationary unit square centred at the origin. Contact 0 slides from the bottom-right corner to the
bottom-left corner along the bottom edge, contact 1 from the bottom-left corner to the top-left corner
along the left edge; tangents point along the direction of sliding, so the stationary L-shaped
effector (Sec. 2.5.2) is continuity-feasible with s_i[k] = +1/N_t."""
    return contact_problem("square slide", hdr, ["x", "y", "theta"], (0.0, 0.0, 0.0), steps,
                           cost=[{"term": "proximity", "weight": 1.0}], max_speed=0.05, max_turn_rate=0.05)


# Pickup (Sec. 2.5.3)
DISK = ngon(24, 1.0, math.radians(-82.5))   # flat bottom edge; edge midpoints at -90 + 15 j degrees
DISK_APOTHEM = math.cos(math.radians(7.5))
PICK_CONTACT_DEG = -75.0
PICK_LIFT = 0.6
PICK_PIVOT = (-1.0, -0.6)
PICK_NT = 20


def disk_edge_point(deg):
    """Midpoint of the 24-gon edge whose outward normal is at angle deg, and its tangent (CCW)."""
    j = round((deg + 75.0) / 15.0) % 24          # edge j (vertex j to j + 1) has its midpoint at -75 + 15 j deg
    a, b = DISK[j], DISK[(j + 1) % 24]
    return lerp(a, b, 0.5), unit((b[0] - a[0], b[1] - a[1]))


GROUND = [(-4.0, -2.0), (4.0, -2.0), (4.0, 0.0), (-4.0, 0.0)]
MIDWALL = [(-4.0, -2.0), (0.0, -2.0), (0.0, 4.0), (-4.0, 4.0)]


def pickup(variant):
    p, t = disk_edge_point(PICK_CONTACT_DEG)
    # counter-clockwise tangent: s > 0 in the pure-rotation reference solution (README)
    steps = []
    for k in range(PICK_NT + 1):
        steps.append({"object": DISK if k == 0 else None,
                      "pose": (0.0, DISK_APOTHEM + PICK_LIFT * k / PICK_NT, 0.0),
                      "contacts": [(p, t)]})
    start = (PICK_PIVOT[0], PICK_PIVOT[1], 0.0)
    if variant == 1:
        dofs, obst, cost = ["y", "theta"], [GROUND], [{"term": "motion", "direction": [0.0, 1.0]}]
        what = "theta and vertical DOFs, ground obstacle only, minimizing J_y (Fig. 2-7b)"
    elif variant == 2:
        dofs, obst, cost = ["y", "theta"], [GROUND, MIDWALL], [{"term": "motion", "direction": [0.0, 1.0]}]
        what = "theta and vertical DOFs, ground and vertical symmetry-plane obstacle, minimizing J_y (Fig. 2-7c)"
    else:
        dofs, obst, cost = ["x", "theta"], [GROUND], [{"term": "path_length"}]
        what = "theta and horizontal DOFs, ground obstacle, minimizing J_s (Fig. 2-7d)"
    hdr = f"""Pickup {variant}, thesis Sec. 2.5.3 (Fig. 2-7, Table 2.1 "pickup {variant}"): {what}.
Generated by scripts/gen-problems.py. A 24-gon disk (circumradius 1) resting on the ground (y = 0) is
lifted straight up by {PICK_LIFT}; one finger (the right one of a mirrored pair) touches it at the
fixed object-frame point at {PICK_CONTACT_DEG} deg (an edge midpoint; contact-invariant)."""
    # README, "Pickup": with the exact SDF alone pickup 1 stops on a staircase (J_y = 4.5e-3); a
    # first solve smoothed with radius 0.02 reaches the thesis's answer, no vertical motion.
    solver = None
    return contact_problem(f"pickup {variant}", hdr, dofs, start, steps, obstacles=obst, cost=cost,
                           max_speed=0.1, max_turn_rate=0.1, solver=solver)


# Jar opener (Sec. 2.5.4)
JAR_NT = 20
JAR_R0, JAR_R1 = 1.0, 0.5
JAR_V0, JAR_V1 = 21, 3   # contact vertices of the lid (225 and 315 deg)


def jar(variant):
    steps = []
    for k in range(JAR_NT + 1):
        r = JAR_R0 + (JAR_R1 - JAR_R0) * k / JAR_NT
        # vertices at -90 + 15 j deg: vertex 21 faces 225 deg, vertex 3 faces 315 deg (a 90-degree V below
        # the lid). Vertex contacts, not edge midpoints: a flat edge at the contact makes the thesis's
        # single-point J_s0 solution infeasible (README, "Jar opener").
        lid = ngon(24, r, math.radians(-90.0))
        c0, c1 = lid[JAR_V0], lid[JAR_V1]
        d0 = unit((lid[JAR_V0 + 1][0] - lid[JAR_V0 - 1][0], lid[JAR_V0 + 1][1] - lid[JAR_V0 - 1][1]))  # (1, -1)/sqrt 2
        d1 = unit((lid[JAR_V1 - 1][0] - lid[JAR_V1 + 1][0], lid[JAR_V1 - 1][1] - lid[JAR_V1 + 1][1]))  # (-1, -1)/sqrt 2
        steps.append({"object": lid, "pose": (0.0, 0.0, 0.0), "contacts": [(c0, d0), (c1, d1)]})
    if variant == 1:
        cost, what, solver = [{"term": "path_length"}], "J_s over both contacts (Fig. 2-8b)", None
    else:
        cost, what = [{"term": "path_length", "contacts": [0]}], "J_s0, contact 0 only (Fig. 2-8c)"
        # README, "Jar opener": reduced (auto's choice) stalls at J_s0 = 0.011 in the first steps;
        # full reaches the single point (J_s0 ~ 4e-11) in ~140 iterations.
        solver = {"parameterization": "full"}
    hdr = f"""Jar opener {variant}, thesis Sec. 2.5.4 (Fig. 2-8, Table 2.1 "jar opener {variant}"), cost {what}.
Generated by scripts/gen-problems.py. k indexes lid size, not time: a 24-gon lid centred at the world
origin shrinks from circumradius {JAR_R0} to {JAR_R1}; two contacts at the vertices at
225 deg and 315 deg, tangents perpendicular to the radius (the same contact geometry for every radius, as a 90-degree V tool touches it)."""
    return contact_problem(f"jar opener {variant}", hdr, ["x", "y", "theta"], (0.0, 0.0, 0.0), steps,
                           cost=cost, max_speed=0.2, max_turn_rate=0.1, solver=solver)


# Screwdriver (Sec. 2.5.5)
SCREWDRIVER = [(0.0, 0.0), (1.0, 0.0), (1.0, 0.1), (2.4, 0.0), (2.4, 0.05), (1.0, 0.2), (1.0, 0.3), (0.0, 0.3)]
SD_K1, SD_K2 = 12, 8
SD_TILT = math.radians(10.0)
SD_BETA0 = math.radians(-45.0)
TABLE = [(-4.0, -2.0), (5.0, -2.0), (5.0, -0.01), (-4.0, -0.01)]


SD_C = 0.7          # reference motion: theta_E = SD_C * theta_O while scooping (README)
SD_S0_SLIDE = 0.04  # reference motion: s_0 per step while sliding


def screwdriver_steps():
    steps = []
    tip = SCREWDRIVER[3]
    for k in range(SD_K1 + SD_K2 + 1):
        if k <= SD_K1:
            u = k / SD_K1
            g = -SD_TILT * u
            b = SD_BETA0 * (1 - u)
            # contact 0: the handle's bottom-left vertex, tangent turning from (-1, 1)/sqrt2 to (-1, 0);
            # contact 1: sliding back along the handle top from x = 0.3 to x = 0.05
            cts = [((0.0, 0.0), (-math.cos(b), -math.sin(b))), ((0.3 - 0.25 * u, 0.3), (-1.0, 0.0))]
        else:
            g = -SD_TILT
            # sliding: both contacts fixed on the handle, tangents parallel (the degenerate phase)
            cts = [((0.0, 0.0), (-1.0, 0.0)), ((0.05, 0.3), (-1.0, 0.0))]
        rt = rot(g, tip)
        steps.append({"object": SCREWDRIVER if k == 0 else None,
                      "pose": (tip[0] - rt[0], tip[1] - rt[1], g), "contacts": cts})
    return steps


def solve_linear(a, b):
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for c in range(n):
        piv = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[piv] = m[piv], m[c]
        for r in range(n):
            if r != c:
                fac = m[r][c] / m[c][c]
                for q in range(c, n + 1):
                    m[r][q] -= fac * m[c][q]
    return [m[i][n] / m[i][i] for i in range(n)]


def screwdriver_reference(steps):
    """The feasible reference motion of README. Scooping: theta_E = SD_C * theta_O, and the position
    and s_0, s_1 solve continuity (Eq. 2.1, linear once theta_E is set). Sliding: theta_E keeps the
    object's orientation in E (forced: d_0 and d_1 are parallel), s_0 = SD_S0_SLIDE, the position from
    contact 0's continuity (the reduced parameterization by s_0 of Sec. 2.5.5)."""
    def world(k, i):
        ob = steps[k]["pose"]
        w = rot(ob[2], steps[k]["contacts"][i][0])
        return (w[0] + ob[0], w[1] + ob[1])

    def tangent_e(k, i, th):
        return unit(rot(steps[k]["pose"][2] - th, steps[k]["contacts"][i][1]))

    poses = [(0.0, 0.0, 0.0)]
    for k in range(1, len(steps)):
        prev = poses[-1]
        pe_prev = [rot(-prev[2], (world(k - 1, i)[0] - prev[0], world(k - 1, i)[1] - prev[1])) for i in range(2)]
        if k <= SD_K1:
            th = SD_C * steps[k]["pose"][2]
        else:
            th = prev[2] + steps[k]["pose"][2] - steps[k - 1]["pose"][2]
        c, sn = math.cos(th), math.sin(th)
        m = []
        for i in range(2):
            a, b = tangent_e(k - 1, i, prev[2]), tangent_e(k, i, th)
            m.append(((a[0] + b[0]) / 2, (a[1] + b[1]) / 2))
        if k <= SD_K1:
            # R(-th)(w_i - p) - pe_prev_i - s_i m_i = 0, unknowns (px, py, s0, s1)
            rows, rhs = [], []
            for i in range(2):
                w = world(k, i)
                rw = (c * w[0] + sn * w[1], -sn * w[0] + c * w[1])
                rows.append([-c, -sn, -m[i][0] if i == 0 else 0.0, -m[i][0] if i == 1 else 0.0])
                rhs.append(pe_prev[i][0] - rw[0])
                rows.append([sn, -c, -m[i][1] if i == 0 else 0.0, -m[i][1] if i == 1 else 0.0])
                rhs.append(pe_prev[i][1] - rw[1])
            px, py, _, _ = solve_linear(rows, rhs)
        else:
            target = (pe_prev[0][0] + SD_S0_SLIDE * m[0][0], pe_prev[0][1] + SD_S0_SLIDE * m[0][1])
            q = rot(th, target)
            w = world(k, 0)
            px, py = w[0] - q[0], w[1] - q[1]
        poses.append((px, py, th))
    return poses


def screwdriver():
    steps = screwdriver_steps()
    hdr = """Screwdriver, thesis Sec. 2.5.5 (Fig. 2-9, Fig. A-2), cost J_const. Generated by scripts/gen-problems.py.
Side view of a screwdriver (handle 1 x 0.3, tapered shaft to the tip at x = 2.4) lying on a table.
Steps 0-12 (scoop): the effector lifts the handle's bottom-left corner (contact 0, a vertex, tangent
turning from 135 deg to 180 deg) while the handle top slides along its upper surface (contact 1, from
x = 0.3 back to 0.05); the screwdriver pivots 10 deg about its tip. Steps 12-20 (slide): the
screwdriver is still and the effector slides further onto the handle; both contacts stay at fixed
handle points and d_0^O = d_1^O (the degenerate phase of Sec. 2.5.5). The table top is at y = -0.01
(README). initial_guess is a feasible motion (README)."""
    return contact_problem("screwdriver", hdr, ["x", "y", "theta"], (0.0, 0.0, 0.0), steps,
                           obstacles=[TABLE], cost=[{"term": "constant"}], max_speed=0.12, max_turn_rate=0.05,
                           solver={"initial_guess": screwdriver_reference(steps)})


# ----------------------------------------------------------------------------- Chapter 3
def perturbed(n, r, a0, seed):
    """Regular n-gon with deterministic perturbations of radius (+-6 %) and angle (+-0.06 rad)."""
    pts = []
    x = seed
    for j in range(n):
        x = (1103515245 * x + 12345) % (2 ** 31)
        dr = (x / 2 ** 31 - 0.5) * 0.12
        x = (1103515245 * x + 12345) % (2 ** 31)
        da = (x / 2 ** 31 - 0.5) * 0.12
        a = a0 + 2 * math.pi * j / n + da
        pts.append((r * (1 + dr) * math.cos(a), r * (1 + dr) * math.sin(a)))
    return pts


def inward_normal(poly_, e):
    a, b = poly_[e], poly_[(e + 1) % len(poly_)]
    d = unit((b[0] - a[0], b[1] - a[1]))
    left = (-d[1], d[0])
    area2 = sum(poly_[i][0] * poly_[(i + 1) % len(poly_)][1] - poly_[(i + 1) % len(poly_)][0] * poly_[i][1]
                for i in range(len(poly_)))
    return left if area2 > 0 else (-left[0], -left[1])


def jaw_contacts(poly_, per_jaw=2):
    """For jaw 0 the edge(s) whose inward normal is closest to +x, for jaw 1 closest to -x: two
    contacts per jaw, on one edge (t = 0.3, 0.7) or on the two best edges (t = 0.5) if both face the
    jaw within 45 degrees. README explains the rule."""
    out = []
    for jaw, sgn in ((0, 1.0), (1, -1.0)):
        scored = sorted(range(len(poly_)), key=lambda e: -sgn * inward_normal(poly_, e)[0])
        best = scored[:2]
        if sgn * inward_normal(poly_, best[1])[0] >= math.cos(math.radians(45)) and \
                sgn * inward_normal(poly_, best[0])[0] < math.cos(math.radians(20)):
            out += [(best[0], jaw, 0.5), (best[1], jaw, 0.5)]
        else:
            out += [(best[0], jaw, 0.3), (best[0], jaw, 0.7)]
    return out


CONVEX = [
    ("square", perturbed(4, 1.0, math.radians(45), 11)),
    ("small hexagon", perturbed(6, 0.8, math.radians(30), 23)),
    ("large hexagon", perturbed(6, 1.5, 0.0, 37)),
    ("octagon", perturbed(8, 1.1, math.radians(22.5), 41)),
]

NONCONVEX = [
    ("T", [(-1.0, 0.4), (-1.0, 1.0), (1.0, 1.0), (1.0, 0.4), (0.3, 0.4), (0.3, -1.0), (-0.3, -1.0), (-0.3, 0.4)]),
    ("M", [(-1.0, -1.0), (-1.0, 1.0), (-0.6, 1.0), (0.0, 0.2), (0.6, 1.0), (1.0, 1.0), (1.0, -1.0), (0.6, -1.0),
           (0.6, 0.3), (0.0, -0.5), (-0.6, 0.3), (-0.6, -1.0)]),
    ("L", [(-0.6, -1.0), (0.8, -1.0), (0.8, -0.5), (-0.1, -0.5), (-0.1, 1.0), (-0.6, 1.0)]),
    ("U", [(-0.9, -0.9), (0.9, -0.9), (0.9, 0.9), (0.45, 0.9), (0.45, -0.4), (-0.45, -0.4), (-0.45, 0.9), (-0.9, 0.9)]),
    ("plus", [(-0.3, -1.0), (0.3, -1.0), (0.3, -0.3), (1.0, -0.3), (1.0, 0.3), (0.3, 0.3), (0.3, 1.0), (-0.3, 1.0),
              (-0.3, 0.3), (-1.0, 0.3), (-1.0, -0.3), (-0.3, -0.3)]),
]

# hand-picked contacts for the non-convex set (edge, jaw, t): README "Non-convex set"
NONCONVEX_CONTACTS = {
    "T": [(6, 0, 0.5), (0, 0, 0.5), (4, 1, 0.5), (2, 1, 0.5)],
    "M": [(0, 0, 0.3), (0, 0, 0.7), (5, 1, 0.3), (5, 1, 0.7)],
    "L": [(5, 0, 0.3), (5, 0, 0.7), (1, 1, 0.5), (3, 1, 0.5)],
    "U": [(7, 0, 0.3), (7, 0, 0.7), (1, 1, 0.3), (1, 1, 0.7)],
    "plus": [(9, 0, 0.5), (11, 0, 0.5), (3, 1, 0.5), (1, 1, 0.5)],
}


def grasp_problem(name, hdr, objects, torque_robust, restarts):
    out = ["# " + l if l else "#" for l in hdr.strip().splitlines()]
    out += ['kind = "grasp"', "friction = 0.3", "preload = 1.0",
            f"torque_robust = {'true' if torque_robust else 'false'}", "wrench = [0.0, 0.0, 0.0]",
            'cost = "compact"', "cost_weight = 1.0", f"restarts = {restarts}", "keep = 5", "seed = 1"]
    for i, (oname, pts, cts) in enumerate(objects):
        out += ["", f"[[objects]]  # {oname}", "polygon = " + poly(pts), "pose = " + vec((4.0 * i, 0.0, 0.0)),
                "contacts = [" + ", ".join("{ edge = %d, jaw = %d, t = %s }" % (e, j, f(t)) for e, j, t in cts) + "]"]
    return "\n".join(out) + "\n"


def grasp_files():
    conv = [(n, p, jaw_contacts(p)) for n, p in CONVEX]
    nonc = [(n, p, NONCONVEX_CONTACTS[n]) for n, p in NONCONVEX]
    files = {}
    files["grasp-compact.toml"] = grasp_problem(
        "compact grippers, regular polygons",
        """Compact gripper for four perturbed regular polygons, thesis Sec. 3.5.1 (Figs. 3-4 to 3-8),
Table 3.1 row 1 (mu = 0.3, 195 NLP runs), w = [0, 0, 0], cost J_PC. Generated by scripts/gen-problems.py.""",
        conv, False, 195)
    files["grasp-torque.toml"] = grasp_problem(
        "torque robustness, regular polygons",
        """Compact, torque-robust gripper for the same four polygons, thesis Sec. 3.5.2 (Figs. 3-9 to 3-13),
Table 3.1 row 2 (mu = 0.3, 20 NLP runs), Problem (3.5) at w = [0,0,+1] and [0,0,-1], cost J_PC.
Generated by scripts/gen-problems.py.""",
        conv, True, 20)
    files["grasp-nonconvex.toml"] = grasp_problem(
        "torque robustness, non-convex objects",
        """Compact, torque-robust gripper for five non-convex objects (T, M, L, U, plus), thesis Sec. 3.5.2
(Figs. 3-14 to 3-18), Table 3.1 row 3 (mu = 0.3, 90 NLP runs). Generated by scripts/gen-problems.py.""",
        nonc, True, 90)
    return files


def quality_file(hdr, friction, preload, wrench, free, objects):
    out = ["# " + l if l else "#" for l in hdr.strip().splitlines()]
    out += ['kind = "grasp-quality"', "friction = " + f(friction), "preload = " + f(preload),
            "wrench = " + vec(wrench), f"free_preload = {'true' if free else 'false'}"]
    for pts, theta, cts in objects:
        out += ["", "[[objects]]", "polygon = " + poly(pts), "theta = " + f(theta),
                "contacts = [" + ", ".join("{ edge = %d, t = %s, jaw = %d }" % (e, f(t), j) for e, t, j in cts) + "]"]
    return "\n".join(out) + "\n"


def quality_files():
    sq2 = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]  # edges: 0 bottom, 1 right, 2 top, 3 left
    files = {}
    files["quality-square.toml"] = quality_file(
        """Validation case (issue 5): square of side 2 centred at the origin, contacts at the middles of the
left edge (jaw 0) and right edge (jaw 1), theta = 0, mu = 0.3, F = 1, no wrench.
Expected quality exactly 2: normal forces [1, 1], tangent forces [0, 0] (derivation in README).""",
        0.3, 1.0, (0.0, 0.0, 0.0), False, [(sq2, 0.0, [(3, 0.5, 0), (1, 0.5, 1)])])
    files["quality-square-rotated.toml"] = quality_file(
        """Fig. 3-1: the same contacts (two per side) on a side-2 square, at theta = 0 (the intuitively good
grasp) and theta = 80 deg (the intuitively bad but feasible grasp: larger quality value), and at
theta = 90 deg, where the jaw axis is parallel to the contact edges and Problem (3.1) is infeasible
(quality null).""",
        0.3, 1.0, (0.0, 0.0, 0.0), False,
        [(sq2, 0.0, [(3, 0.3, 0), (3, 0.7, 0), (1, 0.3, 1), (1, 0.7, 1)]),
         (sq2, math.radians(80.0), [(3, 0.3, 0), (3, 0.7, 0), (1, 0.3, 1), (1, 0.7, 1)]),
         (sq2, math.radians(90.0), [(3, 0.3, 0), (3, 0.7, 0), (1, 0.3, 1), (1, 0.7, 1)])])
    files["quality-torque.toml"] = quality_file(
        """Problem (3.5): free preload, pure external torque w = [0, 0, 1] on the side-2 square with two
contacts per jaw (torque can be resisted) and on a regular hexagon with one contact per jaw (feasible
only if the single contacts can resist torque through friction).""",
        0.3, 1.0, (0.0, 0.0, 1.0), True,
        [(sq2, 0.0, [(3, 0.2, 0), (3, 0.8, 0), (1, 0.2, 1), (1, 0.8, 1)]),
         (ngon(6, 1.0, math.radians(30)), 0.0, [(2, 0.5, 0), (5, 0.5, 1)])])
    files["quality-polygons.toml"] = quality_file(
        """Fig. 3-2 style slices: the four perturbed polygons of grasp-compact.toml with their initial
contacts, at theta = 0 (the file-contract default contacts face the jaws there).""",
        0.3, 1.0, (0.0, 0.0, 0.0), False,
        [(p, 0.0, [(e, t, j) for e, j, t in jaw_contacts(p)]) for _, p in CONVEX])
    return files



# ----------------------------------------------------------------------------- checking
CONTACT_KEYS = {"kind", "name", "effector", "steps", "obstacles", "cost", "solver"}
EFFECTOR_KEYS = {"dofs", "start", "fix_start", "max_speed", "max_turn_rate"}
STEP_KEYS = {"object", "pose", "h", "contacts"}
COST_KEYS = {"term", "weight", "direction", "contacts"}
SOLVER_KEYS = {"parameterization", "max_iterations", "tolerance", "initial_guess", "smoothing"}
GRASP_KEYS = {"kind", "friction", "preload", "torque_robust", "wrench", "cost", "cost_weight", "restarts",
              "keep", "seed", "objects"}
QUALITY_KEYS = {"kind", "friction", "preload", "wrench", "free_preload", "objects"}
EPS = 1e-12


class Bad(Exception):
    pass


def need(cond, msg):
    if not cond:
        raise Bad(msg)


def seg_dist(p, a, b):
    ab = (b[0] - a[0], b[1] - a[1])
    ap = (p[0] - a[0], p[1] - a[1])
    t = max(0.0, min(1.0, (ap[0] * ab[0] + ap[1] * ab[1]) / (ab[0] ** 2 + ab[1] ** 2)))
    return math.hypot(a[0] + t * ab[0] - p[0], a[1] + t * ab[1] - p[1])


def inside(p, pl):
    c = False
    for i in range(len(pl)):
        a, b = pl[i], pl[(i + 1) % len(pl)]
        if (a[1] > p[1]) != (b[1] > p[1]):
            if a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) > p[0]:
                c = not c
    return c


def sdf(p, pl):
    d = min(seg_dist(p, pl[i], pl[(i + 1) % len(pl)]) for i in range(len(pl)))
    return -d if inside(p, pl) else d


def sdf_union(p, pls):
    """Signed distance to a union: exact outside; inside, -(depth in the deepest member), a lower
    bound of the true depth (enough to decide feasibility)."""
    vals = [sdf(p, q) for q in pls]
    neg = [v for v in vals if v < 0]
    return min(neg) if neg else min(vals)


def cross(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def segs_intersect(a, b, c, d):
    def on(p, q, r):
        return min(p[0], r[0]) - EPS <= q[0] <= max(p[0], r[0]) + EPS and min(p[1], r[1]) - EPS <= q[1] <= max(p[1], r[1]) + EPS
    d1, d2, d3, d4 = cross(c, d, a), cross(c, d, b), cross(a, b, c), cross(a, b, d)
    if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)) and d1 * d2 < 0 and d3 * d4 < 0:
        return True
    return (abs(d1) < EPS and on(c, a, d)) or (abs(d2) < EPS and on(c, b, d)) or \
           (abs(d3) < EPS and on(a, c, b)) or (abs(d4) < EPS and on(a, d, b))


def check_polygon(pl, where):
    need(isinstance(pl, list) and len(pl) >= 3, f"{where}: a polygon needs >= 3 vertices")
    for v in pl:
        need(len(v) == 2 and all(math.isfinite(x) for x in v), f"{where}: bad vertex {v}")
    n = len(pl)
    for i in range(n):
        for j in range(i + 1, n):
            need(pl[i] != pl[j], f"{where}: vertices {i} and {j} coincide")
    area2 = sum(pl[i][0] * pl[(i + 1) % n][1] - pl[(i + 1) % n][0] * pl[i][1] for i in range(n))
    need(abs(area2) > 1e-9, f"{where}: zero area")
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            need(not segs_intersect(pl[i], pl[(i + 1) % n], pl[j], pl[(j + 1) % n]),
                 f"{where}: edges {i} and {j} intersect")
    for i in range(n):  # no zero-angle spikes / collinear consecutive edges
        need(abs(cross(pl[i - 1], pl[i], pl[(i + 1) % n])) > 1e-12, f"{where}: vertex {i} is degenerate (collinear)")


def check_contact_on_boundary(pl, p, t, where):
    n = len(pl)
    tn = math.hypot(*t)
    need(tn > 0, f"{where}: zero tangent")
    t = (t[0] / tn, t[1] / tn)
    d = min(seg_dist(p, pl[i], pl[(i + 1) % n]) for i in range(n))
    need(d < 1e-12 * max(1.0, max(abs(x) for v in pl for x in v)), f"{where}: point {p} is {d} off the boundary")
    at_vertex = [i for i in range(n) if math.hypot(p[0] - pl[i][0], p[1] - pl[i][1]) < 1e-12]
    if at_vertex:
        for sgn in (1.0, -1.0):  # neither the tangent nor its antiparallel may point into the object
            q = (p[0] + sgn * 1e-7 * t[0], p[1] + sgn * 1e-7 * t[1])
            need(sdf(q, pl) > -1e-12, f"{where}: vertex tangent {t} (sign {sgn}) points into the object")
    else:
        ok = False
        for i in range(n):
            a, b = pl[i], pl[(i + 1) % n]
            if seg_dist(p, a, b) < 1e-12:
                e = unit((b[0] - a[0], b[1] - a[1]))
                ok = ok or abs(e[0] * t[1] - e[1] * t[0]) < 1e-9
        need(ok, f"{where}: tangent {t} is not along the contact edge")


def to_w(pose, l):
    r = rot(pose[2], l)
    return (r[0] + pose[0], r[1] + pose[1])


def to_e(pose, w):
    return rot(-pose[2], (w[0] - pose[0], w[1] - pose[1]))


def check_contact_file(d, name):
    need(set(d) <= CONTACT_KEYS, f"unknown top-level keys {set(d) - CONTACT_KEYS}")
    eff = d.get("effector", {})
    need(set(eff) <= EFFECTOR_KEYS, f"unknown effector keys {set(eff) - EFFECTOR_KEYS}")
    need(set(eff.get("dofs", [])) <= {"x", "y", "theta"} and eff.get("dofs"), "bad dofs")
    steps = d["steps"]
    need(len(steps) >= 2, "N_t >= 1 needed")
    nc = None
    objs = []
    obj = None
    for k, st in enumerate(steps):
        need(set(st) <= STEP_KEYS, f"steps[{k}]: unknown keys {set(st) - STEP_KEYS}")
        if "object" in st:
            obj = [tuple(v) for v in st["object"]]
            check_polygon(obj, f"steps[{k}].object")
        need(obj is not None, "steps[0] needs an object")
        objs.append(obj)
        need(len(st["pose"]) == 3, f"steps[{k}].pose")
        cs = st["contacts"]
        nc = len(cs) if nc is None else nc
        need(len(cs) == nc and nc >= 1, f"steps[{k}]: contact count {len(cs)} != {nc}")
        for i, c in enumerate(cs):
            need(set(c) == {"point", "tangent"}, f"steps[{k}].contacts[{i}] keys")
            check_contact_on_boundary(obj, tuple(c["point"]), tuple(c["tangent"]), f"steps[{k}].contacts[{i}]")
        need(st.get("h", 1.0) > 0, f"steps[{k}].h")
    for j, ob in enumerate(d.get("obstacles", [])):
        need(set(ob) == {"polygon"}, f"obstacles[{j}] keys")
        check_polygon([tuple(v) for v in ob["polygon"]], f"obstacles[{j}]")
    for j, c in enumerate(d.get("cost", [])):
        need(set(c) <= COST_KEYS, f"cost[{j}] keys")
        need(c["term"] in ("proximity", "motion", "path_length", "constant"), f"cost[{j}].term")
        if c["term"] == "motion":
            need(len(c["direction"]) == 2, "direction")
        if "contacts" in c:
            need(all(0 <= i < nc for i in c["contacts"]), f"cost[{j}].contacts out of range")
    sol = d.get("solver", {})
    need(set(sol) <= SOLVER_KEYS, f"unknown solver keys {set(sol) - SOLVER_KEYS}")
    if "initial_guess" in sol:
        need(len(sol["initial_guess"]) == len(steps), "initial_guess needs N_t + 1 poses")
    return objs, nc


def evaluate_motion(d, objs, poses):
    """Max violation of Problem (2.3) for an effector motion `poses` (s from least squares)."""
    steps = d["steps"]
    nt = len(steps) - 1
    nc = len(steps[0]["contacts"])
    eff = d["effector"]
    start = eff.get("start", [0.0, 0.0, 0.0])
    for c, name in enumerate("x y theta".split()):
        if name not in eff["dofs"]:
            need(all(abs(p[c] - start[c]) < 1e-12 for p in poses), f"reference moves locked DOF {name}")
    need(all(abs(a - b) < 1e-12 for a, b in zip(poses[0], start)), "reference does not start at start")
    pE = [[to_e(poses[k], to_w(steps[k]["pose"], st["point"])) for st in steps[k]["contacts"]] for k in range(nt + 1)]
    dE = [[unit(rot(steps[k]["pose"][2] - poses[k][2], st["tangent"])) for st in steps[k]["contacts"]] for k in range(nt + 1)]
    cont = 0.0
    svals = []
    for k in range(1, nt + 1):
        for i in range(nc):
            m = ((dE[k - 1][i][0] + dE[k][i][0]) / 2, (dE[k - 1][i][1] + dE[k][i][1]) / 2)
            dp = (pE[k][i][0] - pE[k - 1][i][0], pE[k][i][1] - pE[k - 1][i][1])
            s = (dp[0] * m[0] + dp[1] * m[1]) / (m[0] ** 2 + m[1] ** 2)
            svals.append(s)
            cont = max(cont, math.hypot(dp[0] - s * m[0], dp[1] - s * m[1]))
    snaps = [[to_e(poses[j], to_w(steps[j]["pose"], v)) for v in objs[j]] for j in range(nt + 1)]
    obst = [[to_e(poses[j], tuple(v)) for v in ob["polygon"]] for ob in d.get("obstacles", []) for j in range(nt + 1)]
    pen = 0.0
    obs = 0.0
    for k in range(nt + 1):
        for i in range(nc):
            pen = max(pen, -sdf_union(pE[k][i], [snaps[j] for j in range(nt + 1) if j != k]))
            if obst:
                obs = max(obs, -sdf_union(pE[k][i], obst))
    rate = 0.0
    for k in range(1, nt + 1):
        h = steps[k].get("h", 1.0)
        if "max_speed" in eff:
            rate = max(rate, math.hypot(poses[k][0] - poses[k - 1][0], poses[k][1] - poses[k - 1][1]) - h * eff["max_speed"])
        if "max_turn_rate" in eff:
            rate = max(rate, abs(poses[k][2] - poses[k - 1][2]) - h * eff["max_turn_rate"])
    return {"continuity": cont, "penetration": max(pen, 0.0), "obstacles": max(obs, 0.0), "rates": max(rate, 0.0),
            "s_min": min(svals), "s_max": max(svals)}


def solve_one_dof(d, coord):
    """Newton solve of continuity (Eq. 2.1) for N_c = 1 when only pose coordinate `coord` moves."""
    steps = d["steps"]
    start = list(d["effector"].get("start", [0.0, 0.0, 0.0]))
    poses = [tuple(start)]
    for k in range(1, len(steps)):
        prev = poses[-1]
        c_prev = to_e(prev, to_w(steps[k - 1]["pose"], steps[k - 1]["contacts"][0]["point"]))
        d_prev = unit(rot(steps[k - 1]["pose"][2] - prev[2], steps[k - 1]["contacts"][0]["tangent"]))
        w = to_w(steps[k]["pose"], steps[k]["contacts"][0]["point"])

        def F(q, s):
            pose = list(prev)
            pose[coord] = q
            p = to_e(pose, w)
            dk = unit(rot(steps[k]["pose"][2] - pose[2], steps[k]["contacts"][0]["tangent"]))
            return (p[0] - c_prev[0] - s / 2 * (d_prev[0] + dk[0]), p[1] - c_prev[1] - s / 2 * (d_prev[1] + dk[1]))
        q, s = prev[coord], 0.0
        for _ in range(60):
            f0 = F(q, s)
            fq, fs = F(q + 1e-7, s), F(q, s + 1e-7)
            a, b = (fq[0] - f0[0]) / 1e-7, (fs[0] - f0[0]) / 1e-7
            c, e = (fq[1] - f0[1]) / 1e-7, (fs[1] - f0[1]) / 1e-7
            det = a * e - b * c
            dq, ds = (e * f0[0] - b * f0[1]) / det, (-c * f0[0] + a * f0[1]) / det
            q, s = q - dq, s - ds
            if abs(dq) + abs(ds) < 1e-15:
                break
        pose = list(prev)
        pose[coord] = q
        poses.append(tuple(pose))
    return poses


def single_point_x_theta(d):
    """Pickup 3's single-point effector: one effector point follows the contact (s = 0)."""
    steps = d["steps"]
    start = d["effector"]["start"]
    w0 = to_w(steps[0]["pose"], steps[0]["contacts"][0]["point"])
    p = (w0[0] - start[0], w0[1] - start[1])
    r, a0 = math.hypot(*p), math.atan2(p[1], p[0])
    poses = []
    for st in steps:
        w = to_w(st["pose"], st["contacts"][0]["point"])
        a = math.asin((w[1] - start[1]) / r)
        if abs(a - a0) > abs(math.pi - a - a0):
            a = math.pi - a
        poses.append((w[0] - r * math.cos(a), start[1], a - a0))
    return poses


def reference_motions(name, d):
    """Known feasible motions (README, "Feasibility"): name -> list of (label, poses)."""
    steps = d["steps"]
    nt = len(steps) - 1
    if name.startswith("cam"):
        return [("discrete spiral (Newton on Eq. 2.1)", solve_one_dof(d, 2))]
    if name == "square-slide.toml":
        return [("stationary L-shaped effector", [(0.0, 0.0, 0.0)] * (nt + 1))]
    if name in ("pickup-1.toml", "pickup-2.toml"):
        st = d["effector"]["start"]
        lift = [(st[0], st[1] + s["pose"][1] - steps[0]["pose"][1], 0.0) for s in steps]
        return [("pure rotation (J_y = 0)", solve_one_dof(d, 2)), ("vertical translation, single point", lift)]
    if name == "pickup-3.toml":
        return [("single-point effector (J_s = 0)", single_point_x_theta(d))]
    if name.startswith("jar"):
        a = [JAR_APO(k, nt) for k in range(nt + 1)]
        return [("straight V (two flat sides)", [(0.0, math.sqrt(2) * (a[0] - a[k]), 0.0) for k in range(nt + 1)]),
                ("single point on side 0 (s_0 = 0, J_s0 = 0)", jar_single_point(d))]
    if name == "screwdriver.toml":
        return [("initial_guess", [tuple(p) for p in d["solver"]["initial_guess"]])]
    return []


def JAR_APO(k, nt):
    """Distance of the contact vertices from the lid centre (the circumradius)."""
    return JAR_R0 + (JAR_R1 - JAR_R0) * k / nt


def jar_single_point(d):
    """Jar 2's thesis answer: contact 0 stays at one effector point (s_0 = 0) while contact 1
    slides. Per step, Newton on (lid angle in E, s_1) for contact 1's continuity, with the lid's
    position in E fixed by p_0^E[k] = p_0^E[0]. Returns the effector poses (E = (lid in E)^-1)."""
    steps = d["steps"]
    q0 = [tuple(s["contacts"][0]["point"]) for s in steps]
    q1 = [tuple(s["contacts"][1]["point"]) for s in steps]
    t1 = tuple(steps[0]["contacts"][1]["tangent"])
    P = q0[0]

    def p1(k, psi):
        c = (P[0] - rot(psi, q0[k])[0], P[1] - rot(psi, q0[k])[1])
        r = rot(psi, q1[k])
        return (c[0] + r[0], c[1] + r[1])
    psis = [0.0]
    for k in range(1, len(steps)):
        pp = psis[-1]
        prev, dp = p1(k - 1, pp), rot(pp, t1)

        def F(psi, s):
            q, dk = p1(k, psi), rot(psi, t1)
            return (q[0] - prev[0] - s / 2 * (dp[0] + dk[0]), q[1] - prev[1] - s / 2 * (dp[1] + dk[1]))
        psi, s = pp, 0.05
        for _ in range(60):
            f0 = F(psi, s)
            fq, fs = F(psi + 1e-7, s), F(psi, s + 1e-7)
            a, b = (fq[0] - f0[0]) / 1e-7, (fs[0] - f0[0]) / 1e-7
            c, e = (fq[1] - f0[1]) / 1e-7, (fs[1] - f0[1]) / 1e-7
            det = a * e - b * c
            dq, ds = (e * f0[0] - b * f0[1]) / det, (-c * f0[0] + a * f0[1]) / det
            psi, s = psi - dq, s - ds
            if abs(dq) + abs(ds) < 1e-15:
                break
        psis.append(psi)
    poses = []
    for k, psi in enumerate(psis):
        rq = rot(psi, q0[k])
        c = (P[0] - rq[0], P[1] - rq[1])
        th = -psi
        pos = rot(th, c)
        poses.append((-pos[0], -pos[1], th))
    return poses


def check_grasp_file(d, name, quality):
    keys = QUALITY_KEYS if quality else GRASP_KEYS
    need(set(d) <= keys, f"unknown keys {set(d) - keys}")
    need(len(d["objects"]) >= 1, "no objects")
    for o, ob in enumerate(d["objects"]):
        okeys = {"polygon", "theta", "contacts"} if quality else {"polygon", "pose", "contacts"}
        need(set(ob) <= okeys, f"objects[{o}] keys {set(ob) - okeys}")
        pl = [tuple(v) for v in ob["polygon"]]
        check_polygon(pl, f"objects[{o}].polygon")
        jaws = set()
        for c in ob["contacts"]:
            need(set(c) <= {"edge", "t", "jaw"} and {"edge", "jaw"} <= set(c), f"objects[{o}] contact keys")
            need(0 <= c["edge"] < len(pl), f"objects[{o}]: edge {c['edge']} out of range")
            need(0.0 <= c.get("t", 0.5) <= 1.0, f"objects[{o}]: t out of [0, 1]")
            need(c["jaw"] in (0, 1), "jaw")
            jaws.add(c["jaw"])
            if not quality:  # facing: jaw 0's contact normals should point along +x at theta = 0
                n = inward_normal(pl, c["edge"])
                need((n[0] > 0.3) if c["jaw"] == 0 else (n[0] < -0.3),
                     f"objects[{o}]: edge {c['edge']} (inward normal {n}) does not face jaw {c['jaw']}")
        if not quality:
            need(jaws == {0, 1}, f"objects[{o}]: each jaw needs a contact")
        else:
            need(0 in jaws, f"objects[{o}]: jaw 0 carries the preload")


def check_all():
    bad = 0
    for name in sorted(os.listdir(ROOT)):
        if not name.endswith(".toml"):
            continue
        with open(os.path.join(ROOT, name), "rb") as fh:
            d = tomllib.load(fh)
        try:
            if d["kind"] == "contact":
                objs, nc = check_contact_file(d, name)
                line = f"{name}: ok, N_t = {len(d['steps']) - 1}, N_c = {nc}"
                for label, poses in reference_motions(name, d):
                    v = evaluate_motion(d, objs, poses)
                    worst = max(v["continuity"], v["penetration"], v["obstacles"], v["rates"])
                    line += f"\n    reference '{label}': worst violation {worst:.2e} " + \
                            ", ".join(f"{k} {x:.2e}" for k, x in v.items())
                    if name == "pickup-2.toml" and label.startswith("pure rotation"):
                        continue  # expected to violate the symmetry-plane obstacle (README)
                    need(worst < 1e-9, f"reference '{label}' is infeasible: {v}")
                print(line)
            elif d["kind"] in ("grasp", "grasp-quality"):
                check_grasp_file(d, name, d["kind"] == "grasp-quality")
                print(f"{name}: ok, {len(d['objects'])} objects")
            else:
                raise Bad(f"unknown kind {d['kind']}")
        except (Bad, KeyError, TypeError) as e:
            bad += 1
            print(f"{name}: FAIL {type(e).__name__}: {e}")
    return 1 if bad else 0


# ----------------------------------------------------------------------------- writing
# Box tipping: a 1 x 0.6 box tipped 90 degrees about its bottom-right corner on a table
BOX = [(0.0, 0.0), (1.0, 0.0), (1.0, 0.6), (0.0, 0.6)]
BOX_PIVOT = (1.0, 0.0)
BOX_CONTACT = ((0.0, 0.3), (0.0, 1.0))  # middle of the left face, tangent along the face
BOX_TABLE = [(-3.0, -1.0), (4.0, -1.0), (4.0, 0.0), (-3.0, 0.0)]
BOX_NT = 20
BOX_H = 1.0


def box_tipping(max_speed):
    steps = []
    for k in range(BOX_NT + 1):
        a = -0.5 * math.pi * k / BOX_NT  # clockwise about the pivot
        r = rot(a, BOX_PIVOT)
        pose = (BOX_PIVOT[0] - r[0], BOX_PIVOT[1] - r[1], a)
        steps.append({"object": BOX if k == 0 else None, "pose": pose, "h": BOX_H,
                      "contacts": [BOX_CONTACT]})
    slow = f", the effector's speed limited to {max_speed} per step"
    hdr = f"""Box tipping{slow}. Generated by scripts/gen-problems.py.
A 1 x 0.6 box standing on a table (y = 0) is tipped 90 degrees clockwise about its bottom-right corner
(1, 0) in {BOX_NT} steps of h = {BOX_H}. A translating effector (dofs x, y) pushes at the middle of the box's
left face, a fixed point of the object; the proximity cost J_d keeps its surface away from the box. The
speed limit bounds J_d: a translating effector may let the contact slide along its own surface, and
without a limit its surface could run arbitrarily far from the box (J_d unbounded below)."""
    name = "box tipping" if max_speed > 0.25 else "box tipping, slow"
    return contact_problem(name, hdr, ["x", "y"], (0.0, 0.3, 0.0), steps, obstacles=[BOX_TABLE],
                           cost=[{"term": "proximity", "weight": 1.0}], max_speed=max_speed)


def all_files():
    files = {"cam.toml": cam(10)}
    for n in (20, 40, 80):
        files[f"cam-{n}.toml"] = cam(n)
    files["square-slide.toml"] = square_slide()
    for v in (1, 2, 3):
        files[f"pickup-{v}.toml"] = pickup(v)
    for v in (1, 2):
        files[f"jar-{v}.toml"] = jar(v)
    files["screwdriver.toml"] = screwdriver()
    files["box-tipping.toml"] = box_tipping(1.0)
    files["box-tipping-slow.toml"] = box_tipping(0.25)
    files.update(grasp_files())
    files.update(quality_files())
    return files


def write_all():
    os.makedirs(ROOT, exist_ok=True)
    for name, text in all_files().items():
        with open(os.path.join(ROOT, name), "w") as fh:
            fh.write(text)
        print("wrote problems/" + name)


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "--cam":
        sys.stdout.write(cam(int(sys.argv[2])))
    elif len(sys.argv) >= 2 and sys.argv[1] == "--check":
        raise SystemExit(check_all())
    else:
        write_all()
