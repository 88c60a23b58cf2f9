#!/usr/bin/env python3
"""Writes tests/data/reference/<cell>.json: Pinocchio and coal reference values for the shipped
cells, which tests/reference.rs compares with the crate's own kinematics, dynamics and distances.

For every cell (cells/<cell>.toml) and each of its arms this script rebuilds, independently of the
crate, the arm as the cell loader defines it:

* the Pinocchio model of the arm's URDF (`pin.buildModelFromUrdf`), its collision geometry
  (`pin.buildGeomFromUrdf(..., pin.COLLISION, package_dirs)`);
* the inputs: the movable, non-mimic joints on the path from `root` to `tip`; every other
  movable joint held at the cell's `hold` value (default 0), a mimic joint following its master;
* the chain's links: the subtree of `root`; the bodies: every collision of every link an input
  moves (meshes as the convex hull of their vertices, boxes, cylinders and spheres exact);
* the root placed at the cell's `base` (world ← root = base, then root → link from Pinocchio).

It draws random configurations within the joint limits (and near-contact ones, by bisecting
between a separated and a colliding configuration) and stores per configuration:

* `frames`: the world pose of a few chain links (the tip and two random links of the subtree),
  from `data.oMf` of the BODY frame of that name;
* `jacobians`: the world-frame linear Jacobian (3 × dof) of two random link-fixed points
  (`pin.getFrameJacobian(..., LOCAL_WORLD_ALIGNED)` shifted to the point);
* `mass`: `pin.crba` (upper triangle stored; Pinocchio only fills that one);
* `rnea`: a random (dq, ddq) and `pin.rnea` with the world's gravity (0, 0, -9.81);
* `distance`: the minimum over the guard's body pairs (arm 1 × arm 2 minus `ignore_pairs`, and
  every obstacle against both arms) of coal's distance (`coal.distance` with `gjk_tolerance`
  1e-12), and, for every pair within 1e-5 m of that minimum, a certified exact distance: GJK in
  40-digit arithmetic (mpmath) with exact support functions, run until its primal value (the
  distance of two feasible points, exact convex combinations of the bodies' points) and its dual
  value (a separating plane's offset, with the exact support point) agree to 1e-18 m; and coal
  with its default request (GJK tolerance 1e-6) on the same pairs, to show what that gives.

Before writing anything it checks the exact distance against closed forms and brute force
(`self_test`). tests/data/reference/README.md describes the files and the results.

Run with a venv that has pin, coal, example-robot-data, numpy and mpmath (versions and the
install command in tests/data/reference/README.md), e.g.:
    /tmp/refvenv/bin/python tests/reference/make_reference.py [--cells ur5_pair,...]
"""

import argparse
import itertools
import json
import math
import os
import sys
import tempfile
import time
import tomllib
import xml.etree.ElementTree as ET

import coal
import mpmath as mp
import numpy as np
import pinocchio as pin

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
GRAVITY = np.array([0.0, 0.0, -9.81])
GJK_TOLERANCE = 1e-12
# Pairs within this of coal's minimum get the exact check: coal at 1e-12 is off by a few 1e-9 on
# cylinders at most, so the true minimum is among them.
CANDIDATE_BAND = 1e-5
# Distance of the certified interval's ends at which the exact GJK stops.
EXACT_GAP = mp.mpf("1e-18")
EXACT_MAX_ITER = 2000
# Squared norm below which the min-norm point is the origin in all but rounding.
CONTACT_SQ = mp.mpf("1e-60")
mp.mp.dps = 40


# ----------------------------------------------------------------------------------------------
# The arm as the cell loader defines it


class Urdf:
    """The joint tree of a URDF, parsed on its own (not through Pinocchio) for the chain rules."""

    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.xml = root
        self.links = [l.get("name") for l in root.findall("link")]
        self.collisions = {l.get("name"): len(l.findall("collision")) for l in root.findall("link")}
        self.joints = {}
        self.child_joints = {name: [] for name in self.links}
        self.parent_joint = {}
        for j in root.findall("joint"):
            name = j.get("name")
            mimic = j.find("mimic")
            limit = j.find("limit")
            info = {
                "name": name,
                "type": j.get("type"),
                "parent": j.find("parent").get("link"),
                "child": j.find("child").get("link"),
                "mimic": None
                if mimic is None
                else (
                    mimic.get("joint"),
                    float(mimic.get("multiplier", "1")),
                    float(mimic.get("offset", "0")),
                ),
                "lower": None if limit is None else float(limit.get("lower", "0")),
                "upper": None if limit is None else float(limit.get("upper", "0")),
            }
            self.joints[name] = info
            self.child_joints[info["parent"]].append(name)
            self.parent_joint[info["child"]] = name

    def movable(self, j):
        return self.joints[j]["type"] in ("revolute", "continuous", "prismatic")

    def path(self, root, tip):
        out, cur = [], tip
        while cur != root:
            j = self.parent_joint[cur]
            out.append(j)
            cur = self.joints[j]["parent"]
        return out[::-1]

    def subtree(self, root):
        out, stack = [], [root]
        while stack:
            l = stack.pop()
            out.append(l)
            for j in reversed(self.child_joints[l]):
                stack.append(self.joints[j]["child"])
        return out


def rpy_pose(xyz, rpy):
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz, dtype=float))


class Arm:
    def __init__(self, cell_dir, spec, pkg_root):
        self.urdf_path = os.path.normpath(os.path.join(cell_dir, spec["urdf"]))
        self.root, self.tip = spec["root"], spec["tip"]
        base = spec["base"]
        self.base = rpy_pose(base.get("xyz", [0, 0, 0]), base.get("rpy", [0, 0, 0]))
        self.hold = dict(spec.get("hold", {}))
        u = Urdf(self.urdf_path)
        self.urdf = u
        self.inputs = [
            j for j in u.path(self.root, self.tip) if u.movable(j) and u.joints[j]["mimic"] is None
        ]
        self.links = u.subtree(self.root)
        self.q_min, self.q_max = [], []
        for j in self.inputs:
            info = u.joints[j]
            if info["type"] == "continuous" or info["lower"] is None:
                self.q_min.append(-math.pi)
                self.q_max.append(math.pi)
            else:
                self.q_min.append(info["lower"])
                self.q_max.append(info["upper"])

        # Every movable joint's drive: (input index, multiplier, offset) or a held value.
        self.drive = {}
        for j, info in u.joints.items():
            if not u.movable(j):
                continue
            cur, mult, off = j, 1.0, 0.0
            while u.joints[cur]["mimic"] is not None:
                master, m, o = u.joints[cur]["mimic"]
                off += mult * o
                mult *= m
                cur = master
            if cur in self.inputs:
                self.drive[j] = ("input", self.inputs.index(cur), mult, off)
            else:
                self.drive[j] = ("held", mult * self.hold.get(cur, 0.0) + off)

        # Links some input moves (through a path joint or a mimic of one).
        moved = set()
        for l in self.links:
            j = u.parent_joint.get(l)
            if l == self.root or j is None:
                continue
            parent = u.joints[j]["parent"]
            if parent in moved or (j in self.drive and self.drive[j][0] == "input"):
                moved.add(l)
        self.moved = [l for l in self.links if l in moved]

        self.model = pin.buildModelFromUrdf(self.urdf_path)
        self.data = self.model.createData()
        # Collisions of links the arm does not move are not bodies (and Baxter's torso meshes
        # are not shipped): strip them before Pinocchio reads the geometry.
        xml = ET.fromstring(ET.tostring(u.xml))
        for l in xml.findall("link"):
            if l.get("name") not in moved:
                for c in l.findall("collision"):
                    l.remove(c)
        self.geom = pin.buildGeomFromUrdfString(
            self.model, ET.tostring(xml, encoding="unicode"), pin.COLLISION, package_dirs=[pkg_root]
        )
        self.gdata = self.geom.createData()

        self.frame_id = {}
        for l in self.links:
            fid = self.model.getFrameId(l, pin.BODY)
            if fid < self.model.nframes:
                self.frame_id[l] = fid
        # Velocity index of each movable joint in Pinocchio's model.
        self.v_index = {}
        for jid in range(1, self.model.njoints):
            name = self.model.names[jid]
            if self.model.nvs[jid] != 1:
                raise SystemExit(f"{name}: joints with nv != 1 are not handled")
            self.v_index[name] = self.model.idx_vs[jid]

        # G maps the arm's input velocities to Pinocchio's: a path joint's column, plus its
        # mimics' with their multipliers.
        n = len(self.inputs)
        self.G = np.zeros((self.model.nv, n))
        for j, d in self.drive.items():
            if d[0] == "input":
                self.G[self.v_index[j], d[1]] += d[2]

        self.bodies = []
        count = {}
        for gi, o in enumerate(self.geom.geometryObjects):
            link = self.model.frames[o.parentFrame].name
            if link not in moved:
                continue
            k = count.get(link, 0)
            count[link] = k + 1
            if np.any(np.asarray(o.meshScale) != 1.0):
                raise SystemExit(f"{o.name}: mesh scales other than 1 are not handled")
            self.bodies.append(make_body(gi, link, k, o.geometry))
        for l in self.moved:
            if count.get(l, 0) != u.collisions[l]:
                raise SystemExit(f"{l}: Pinocchio read {count.get(l, 0)} collisions, the URDF has {u.collisions[l]}")

    def full_q(self, q):
        qf = pin.neutral(self.model)
        for jid in range(1, self.model.njoints):
            name = self.model.names[jid]
            d = self.drive.get(name)
            if d is None:
                continue
            value = d[2] * q[d[1]] + d[3] if d[0] == "input" else d[1]
            idx = self.model.idx_qs[jid]
            if self.model.nqs[jid] == 1:
                qf[idx] = value
            else:  # continuous joints: (cos, sin)
                qf[idx], qf[idx + 1] = math.cos(value), math.sin(value)
        return qf

    def world_of_pin(self):
        """world ← Pinocchio's universe: the base, after Pinocchio's universe → root."""
        return self.base * self.data.oMf[self.frame_id[self.root]].inverse()

    def update(self, q):
        """Kinematics at q; returns world ← universe."""
        qf = self.full_q(q)
        self.qf = qf
        pin.forwardKinematics(self.model, self.data, qf)
        pin.updateFramePlacements(self.model, self.data)
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata, qf)
        self.W = self.world_of_pin()
        return self.W

    def body_poses(self):
        return [self.W * self.gdata.oMg[b["gi"]] for b in self.bodies]


def make_body(gi, link, k, geometry):
    kind = type(geometry).__name__
    if kind == "Box":
        h = np.asarray(geometry.halfSide, dtype=float)
        corners = np.array([[sx * h[0], sy * h[1], sz * h[2]] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return {"gi": gi, "link": link, "k": k, "kind": "box", "coal": coal.Box(*(2 * h)), "points": corners}
    if kind == "Cylinder":
        return {
            "gi": gi,
            "link": link,
            "k": k,
            "kind": "cylinder",
            "coal": coal.Cylinder(geometry.radius, 2 * geometry.halfLength),
            "radius": geometry.radius,
            "half": geometry.halfLength,
        }
    if kind == "Sphere":
        return {"gi": gi, "link": link, "k": k, "kind": "sphere", "coal": coal.Sphere(geometry.radius), "radius": geometry.radius}
    if kind.startswith("BVHModel"):
        points = np.asarray(geometry.vertices(), dtype=float).copy()
        # A real hull (qhull): coal's `buildConvexRepresentation` keeps the mesh's own triangles
        # as the hull's neighbour graph, and its hill-climbing support then stops at local
        # maxima of a non-convex mesh (distances centimetres too long on the UR5's wrists).
        geometry.buildConvexHull(False, "Qt")
        return {"gi": gi, "link": link, "k": k, "kind": "hull", "coal": geometry.convex, "points": points}
    raise SystemExit(f"{link}: collision geometry {kind} is not handled")


def make_obstacle(spec):
    pose = spec.get("pose", {})
    T = rpy_pose(pose.get("xyz", [0, 0, 0]), pose.get("rpy", [0, 0, 0]))
    if "box" in spec:
        s = np.array(spec["box"]["size"], dtype=float)
        b = make_body(-1, spec["name"], 0, coal.Box(*s))
    elif "cylinder" in spec:
        c = spec["cylinder"]
        b = make_body(-1, spec["name"], 0, coal.Cylinder(c["radius"], c["length"]))
    elif "sphere" in spec:
        b = make_body(-1, spec["name"], 0, coal.Sphere(spec["sphere"]["radius"]))
    else:
        raise SystemExit(f"obstacle {spec['name']}: only box, cylinder and sphere obstacles are handled")
    b["pose"] = T
    return b


# ----------------------------------------------------------------------------------------------
# Exact distance: GJK in 40-digit arithmetic with a primal-dual certificate


def mpv(x):
    return [mp.mpf(float(c)) for c in x]


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def sub(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def scale(a, s):
    return [a[0] * s, a[1] * s, a[2] * s]


class ExactShape:
    """A body placed in the world with an exact support function. The body is the one the float
    world pose defines: hull and box vertices transformed in double precision (as both
    implementations compare against), curved shapes by their float centre and axis."""

    def __init__(self, body, T):
        self.kind = body["kind"]
        R, t = T.rotation, T.translation
        if self.kind in ("hull", "box"):
            self.f = body["points"] @ R.T + t
            self.m = [mpv(p) for p in self.f]
            self.centre = mpv(self.f.mean(axis=0))
        else:
            self.c = mpv(t)
            self.centre = self.c
            self.r = mp.mpf(body["radius"])
            if self.kind == "cylinder":
                a = mpv(R[:, 2])
                self.a = scale(a, 1 / mp.sqrt(dot(a, a)))
                self.h = mp.mpf(body["half"])

    def support(self, d):
        if self.kind in ("hull", "box"):
            df = np.array([float(c) for c in d])
            n = np.linalg.norm(df)
            if n == 0:
                return self.m[0]
            dots = self.f @ (df / n)
            # Float dot products are within ~1e-15 of the exact ones: the exact maximiser is
            # among those within 1e-9 of the float maximum.
            cand = np.nonzero(dots >= dots.max() - 1e-9)[0]
            best, bp = None, None
            for i in cand:
                v = dot(self.m[i], d)
                if best is None or v > best:
                    best, bp = v, self.m[i]
            return bp
        if self.kind == "sphere":
            n = mp.sqrt(dot(d, d))
            return self.c if n == 0 else [self.c[i] + self.r * d[i] / n for i in range(3)]
        ad = dot(self.a, d)
        p = list(self.c)
        if ad != 0:
            p = [p[i] + (self.h if ad > 0 else -self.h) * self.a[i] for i in range(3)]
        perp = [d[i] - ad * self.a[i] for i in range(3)]
        n = mp.sqrt(dot(perp, perp))
        if n != 0:
            p = [p[i] + self.r * perp[i] / n for i in range(3)]
        return p


def min_norm(W):
    """The point of least norm in the hull of the ≤ 4 points W[i][0], by trying every face: the
    optimum is the affine projection onto the face whose relative interior holds it, so the least
    norm among the faces' projections with positive barycentric coordinates is exact. Returns
    (squared norm, kept indices, barycentric coordinates)."""
    best = None
    n = len(W)
    for mask in range(1, 1 << n):
        idx = [i for i in range(n) if mask >> i & 1]
        pts = [W[i][0] for i in idx]
        if len(idx) == 1:
            lam = [mp.mpf(1)]
        else:
            p0 = pts[0]
            E = [sub(p, p0) for p in pts[1:]]
            G = mp.matrix([[dot(a, b) for b in E] for a in E])
            rhs = mp.matrix([-dot(a, p0) for a in E])
            try:
                mu = mp.lu_solve(G, rhs)
            except ZeroDivisionError:
                continue
            lam = [1 - sum(mu)] + [mu[i] for i in range(len(E))]
            if any(l <= 0 for l in lam):
                continue
        # The point is formed from the coordinates (not from the solve), so it is a convex
        # combination of the points whatever the conditioning of the face.
        p = [sum(lam[k] * pts[k][i] for k in range(len(idx))) for i in range(3)]
        nn = dot(p, p)
        if best is None or nn < best[0]:
            best = (nn, idx, lam, p)
    return best


def exact_distance(A, B):
    """Certified distance between two convex bodies: (lower, upper, p1, p2, iterations), with
    upper = |p1 − p2| for p1 ∈ A and p2 ∈ B exact convex combinations of the bodies' points, and
    lower = the offset of a plane separating them (the exact support point's), so the distance is
    in [max(lower, 0), upper]. When the simplex's hull holds the origin (to within 1e-30 m, the
    40-digit rounding) the bodies intersect and both are 0."""
    d0 = sub(A.centre, B.centre)
    if dot(d0, d0) == 0:
        d0 = [mp.mpf(1), mp.mpf(0), mp.mpf(0)]
    a, b = A.support(scale(d0, -1)), B.support(d0)
    W = [(sub(a, b), a, b)]
    lam = [mp.mpf(1)]
    v = W[0][0]
    lower = mp.mpf("-inf")
    it = 0
    for it in range(1, EXACT_MAX_ITER + 1):
        vv = dot(v, v)
        if vv <= CONTACT_SQ:
            # The origin is in the simplex (up to 40-digit rounding): the bodies intersect.
            lower = mp.mpf(0)
            break
        nv = mp.sqrt(vv)
        a, b = A.support(scale(v, -1)), B.support(v)
        s = sub(a, b)
        lower = max(lower, dot(v, s) / nv)
        if nv - lower <= EXACT_GAP or any(s == w[0] for w in W):
            break
        W.append((s, a, b))
        nn, idx, lam, v = min_norm(W)
        W = [W[i] for i in idx]
    p1 = [sum(lam[k] * W[k][1][i] for k in range(len(W))) for i in range(3)]
    p2 = [sum(lam[k] * W[k][2][i] for k in range(len(W))) for i in range(3)]
    upper = mp.sqrt(dot(sub(p1, p2), sub(p1, p2)))
    if lower == 0 and upper * upper <= CONTACT_SQ:
        upper = mp.mpf(0)
    return lower, upper, p1, p2, it


# ----------------------------------------------------------------------------------------------
# The cell


class Cell:
    def __init__(self, path, pkg_tmp):
        with open(path, "rb") as f:
            spec = tomllib.load(f)
        self.name = spec["name"]
        cell_dir = os.path.dirname(path)
        self.arms = []
        for a in spec["arm"]:
            pkg_root = os.path.join(pkg_tmp, f"{self.name}_{len(self.arms)}")
            os.makedirs(pkg_root, exist_ok=True)
            for pkg, d in a.get("package_dirs", {}).items():
                link = os.path.join(pkg_root, pkg)
                if not os.path.lexists(link):
                    os.symlink(os.path.normpath(os.path.join(cell_dir, d)), link)
            self.arms.append(Arm(cell_dir, a, pkg_root))
        self.obstacles = [make_obstacle(o) for o in spec.get("obstacle", [])]
        self.ignore = []
        for p in spec.get("ignore_pairs", []):
            self.ignore.append(tuple(tuple(s.split(":", 1)) for s in p))
        self.pairs = []
        a1, a2 = self.arms
        for i, b1 in enumerate(a1.bodies):
            for j, b2 in enumerate(a2.bodies):
                self.add_pair(("arm1", i, b1), ("arm2", j, b2))
        for o, ob in enumerate(self.obstacles):
            for i, b1 in enumerate(a1.bodies):
                self.add_pair(("arm1", i, b1), ("obstacle", o, ob))
            for j, b2 in enumerate(a2.bodies):
                self.add_pair(("obstacle", o, ob), ("arm2", j, b2))
        self.arm_pairs = [i for i, (s1, s2) in enumerate(self.pairs) if s1[0] != "obstacle" and s2[0] != "obstacle"]
        self.request = coal.DistanceRequest()
        self.request.enable_signed_distance = True
        self.request.gjk_tolerance = GJK_TOLERANCE
        self.request.gjk_max_iterations = 10000
        # Coal's defaults (GJK tolerance 1e-6), to show what they give.
        self.request_default = coal.DistanceRequest()
        self.request_default.enable_signed_distance = True

    def add_pair(self, s1, s2):
        names = {(s1[0], s1[2]["link"]), (s2[0], s2[2]["link"])}
        for a, b in self.ignore:
            if {a, b} == names:
                return
        self.pairs.append((s1, s2))

    def placed(self, q1, q2):
        """World poses of every body: {owner: [SE3, ...]}."""
        self.arms[0].update(q1)
        self.arms[1].update(q2)
        return {
            "arm1": self.arms[0].body_poses(),
            "arm2": self.arms[1].body_poses(),
            "obstacle": [o["pose"] for o in self.obstacles],
        }

    def coal_pair(self, i, poses, request):
        s1, s2 = self.pairs[i]
        T1, T2 = poses[s1[0]][s1[1]], poses[s2[0]][s2[1]]
        res = coal.DistanceResult()
        coal.distance(
            s1[2]["coal"],
            coal.Transform3s(T1.rotation, T1.translation),
            s2[2]["coal"],
            coal.Transform3s(T2.rotation, T2.translation),
            request,
            res,
        )
        return res.min_distance

    def coal_distances(self, poses):
        return np.array([self.coal_pair(i, poses, self.request) for i in range(len(self.pairs))])

    def min_coal(self, q1, q2, arms_only=False):
        d = self.coal_distances(self.placed(q1, q2))
        return max((d[self.arm_pairs] if arms_only else d).min(), 0.0)

    def ident(self, s):
        return [s[0], s[2]["link"], s[2]["k"]]


def random_q(arm, rng):
    return rng.uniform(arm.q_min, arm.q_max)


def sample_configurations(cell, rng, n_random, n_near):
    """n_random configurations drawn uniformly within the limits (at most a fifth of them in
    contact, so the distance check mostly sees separated arms), then n_near ones with the
    minimum distance in (0, 5 cm], found by bisecting between a separated and a colliding
    configuration."""
    a1, a2 = cell.arms
    separated, colliding = [], []
    max_colliding = n_random // 5
    while len(separated) + len(colliding) < n_random or not colliding:
        q1, q2 = random_q(a1, rng), random_q(a2, rng)
        d = cell.min_coal(q1, q2)
        if d > 0:
            if len(separated) + min(len(colliding), max_colliding) < n_random:
                separated.append((q1, q2))
        elif len(colliding) < max(max_colliding, 1):
            colliding.append((q1, q2))
    configs = [(q1, q2, "random") for q1, q2 in separated + colliding[:max_colliding]]
    rng.shuffle(configs)
    near = []
    while len(near) < n_near:
        # With obstacles, every other near-contact configuration is near contact between the
        # arms themselves (the table is otherwise nearly always the closest body).
        arms_only = bool(cell.obstacles) and len(near) % 2 == 1
        qs1, qs2 = random_q(a1, rng), random_q(a2, rng)
        if cell.min_coal(qs1, qs2, arms_only) <= 0:
            continue
        while True:
            qc1, qc2 = random_q(a1, rng), random_q(a2, rng)
            if cell.min_coal(qc1, qc2, arms_only) <= 0:
                break
        target = 10 ** rng.uniform(-4, math.log10(0.05))
        lo, hi = 0.0, 1.0  # d(lo) > target, d(hi) = 0
        best = None
        for _ in range(60):
            t = 0.5 * (lo + hi)
            q1, q2 = qs1 + t * (qc1 - qs1), qs2 + t * (qc2 - qs2)
            d = cell.min_coal(q1, q2, arms_only)
            if d > target:
                lo = t
            else:
                hi = t
                if d > 0:
                    best = (q1, q2, d)
            if best is not None and 0.5 * target <= best[2] <= target:
                break
        if best is not None and best[2] <= 0.05:
            near.append((best[0], best[1], "near"))
    return configs + near


def pose_json(T):
    return {"rot": [float(x) for x in T.rotation.reshape(-1)], "trans": [float(x) for x in T.translation]}


def arm_record(arm, q, rng, full):
    """Kinematics and dynamics of one arm at q (arm.update(q) already run)."""
    W = arm.W
    rec = {"q": [float(x) for x in q]}
    if not full:
        return rec
    model, data = arm.model, arm.data
    qf = arm.qf
    names = [arm.tip] + list(rng.choice([l for l in arm.links if l != arm.tip], 2, replace=False))
    rec["frames"] = [{"link": l, **pose_json(W * data.oMf[arm.frame_id[l]])} for l in names]

    pin.computeJointJacobians(model, data, qf)
    pin.updateFramePlacements(model, data)
    jac = []
    for l in rng.choice(arm.moved, 2, replace=False):
        fid = arm.frame_id[l]
        p_local = rng.uniform(-0.15, 0.15, 3)
        oMf = data.oMf[fid]
        J6 = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        r = oMf.rotation @ p_local  # point − frame origin, in Pinocchio's world axes
        Jv = J6[:3] - pin.skew(r) @ J6[3:]
        J = W.rotation @ Jv @ arm.G
        jac.append({"link": str(l), "point": [float(x) for x in p_local], "J": [float(x) for x in J.reshape(-1)]})
    rec["jacobians"] = jac

    M = pin.crba(model, data, qf)
    M = np.triu(M) + np.triu(M, 1).T
    Ma = arm.G.T @ M @ arm.G
    n = len(q)
    rec["mass"] = [float(Ma[i, j]) for i in range(n) for j in range(i, n)]

    dq = rng.uniform(-1, 1, n)
    ddq = rng.uniform(-1, 1, n)
    # Gravity in Pinocchio's universe axes. A mimic joint's velocity and acceleration follow its
    # master's through G (offsets do not enter derivatives).
    model.gravity = pin.Motion(np.concatenate([W.rotation.T @ GRAVITY, np.zeros(3)]))
    tau_full = pin.rnea(model, data, qf, arm.G @ dq, arm.G @ ddq)
    tau = arm.G.T @ tau_full
    rec["rnea"] = {"dq": [float(x) for x in dq], "ddq": [float(x) for x in ddq], "tau": [float(x) for x in tau]}
    return rec


def distance_record(cell, q1, q2):
    """Coal's and the exact minimum over the guard's pairs ("all") and, for a cell with
    obstacles, over the arm-arm pairs alone ("arms")."""
    poses = cell.placed(q1, q2)
    d = cell.coal_distances(poses)
    exact = {}

    def certify(i):
        if i not in exact:
            s1, s2 = cell.pairs[i]
            A = ExactShape(s1[2], poses[s1[0]][s1[1]])
            B = ExactShape(s2[2], poses[s2[0]][s2[1]])
            lo, hi, _, _, it = exact_distance(A, B)
            exact[i] = (max(lo, mp.mpf(0)), hi, it)
        return exact[i]

    def record(subset):
        k = min(subset, key=lambda i: d[i])
        dmin = float(d[k])
        if dmin < 0:
            # In contact: one pair certified at 0 settles the minimum.
            cand = [k]
        else:
            cand = sorted((i for i in subset if d[i] <= dmin + CANDIDATE_BAND), key=lambda i: d[i])
        pairs = []
        for i in cand:
            lo, hi, it = certify(i)
            s1, s2 = cell.pairs[i]
            pairs.append(
                {
                    "side1": cell.ident(s1),
                    "side2": cell.ident(s2),
                    "coal": float(d[i]),
                    "coal_default": float(cell.coal_pair(i, poses, cell.request_default)),
                    "exact": float(hi),
                    "exact_lower": float(lo),
                    "certified": bool(hi - lo <= mp.mpf("1e-15")),
                    "exact_iterations": it,
                }
            )
        rec = {
            "coal": max(dmin, 0.0),
            "coal_pair": [cell.ident(cell.pairs[k][0]), cell.ident(cell.pairs[k][1])],
            "candidates": pairs,
        }
        if all(p["certified"] for p in pairs):
            rec["exact"] = min(p["exact"] for p in pairs)
            rec["coal_error"] = rec["coal"] - rec["exact"]
        return rec

    out = {"all": record(range(len(cell.pairs)))}
    if cell.obstacles:
        out["arms"] = record(cell.arm_pairs)
    return out


def make_cell(path, n_random, n_near, seed, pkg_tmp):
    t0 = time.time()
    cell = Cell(path, pkg_tmp)
    rng = np.random.default_rng(seed)
    configs = sample_configurations(cell, rng, n_random, n_near)
    print(f"{cell.name}: {len(cell.pairs)} pairs, {len(configs)} configurations ({time.time() - t0:.0f} s)", file=sys.stderr)
    out = []
    worst = 0.0
    for c, (q1, q2, kind) in enumerate(configs):
        full = kind == "random"
        dist = distance_record(cell, q1, q2)
        # distance_record ran both arms' kinematics at (q1, q2).
        arms = [arm_record(cell.arms[a], q, rng, full) for a, q in enumerate((q1, q2))]
        out.append({"kind": kind, "arms": arms, "distance": dist})
        for r in dist.values():
            if "coal_error" in r:
                worst = max(worst, abs(r["coal_error"]))
        if c % 25 == 0:
            print(f"  {c}/{len(configs)} ({time.time() - t0:.0f} s), worst |coal − exact| {worst:.2e}", file=sys.stderr)
    return {
        "cell": cell.name,
        "cell_file": os.path.relpath(path, REPO),
        "generator": {
            "script": "tests/reference/make_reference.py",
            "seed": seed,
            "pinocchio": pin.__version__,
            "coal": coal.__version__,
            "mpmath": mp.__version__,
            "numpy": np.__version__,
            "gjk_tolerance": GJK_TOLERANCE,
            "gjk_tolerance_default": coal.DistanceRequest().gjk_tolerance,
            "candidate_band": CANDIDATE_BAND,
            "mp_dps": mp.mp.dps,
        },
        "gravity": list(GRAVITY),
        "arms": [
            {"root": a.root, "tip": a.tip, "joints": a.inputs, "links": a.links, "moved": a.moved, "bodies": [[b["link"], b["k"], b["kind"]] for b in a.bodies]}
            for a in cell.arms
        ],
        "obstacles": [o["link"] for o in cell.obstacles],
        "pairs": len(cell.pairs),
        "configurations": out,
    }


def self_test(rng, n=40):
    """The exact distance against closed forms: spheres, axis-aligned boxes, parallel cylinders
    side by side, a sphere over a cylinder's cap; and on random pairs of hulls, the certified
    interval against the brute-force minimum over every vertex/face and edge/edge feature pair
    (exact enough in double precision for well-separated random hulls). Raises on a mismatch."""

    def body_sphere(r):
        return {"kind": "sphere", "radius": r}

    def body_box(h):
        h = np.asarray(h, dtype=float)
        pts = np.array([[sx * h[0], sy * h[1], sz * h[2]] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return {"kind": "box", "points": pts}

    def body_cyl(r, h):
        return {"kind": "cylinder", "radius": r, "half": h}

    def rot():
        return pin.exp3(rng.normal(size=3))

    worst = 0.0
    for _ in range(n):
        cases = []
        c1, c2 = rng.normal(size=3), rng.normal(size=3)
        r1, r2 = rng.uniform(0.05, 0.4, 2)
        cases.append((body_sphere(r1), pin.SE3(rot(), c1), body_sphere(r2), pin.SE3(rot(), c2), max(np.linalg.norm(c1 - c2) - r1 - r2, 0)))
        h1, h2 = rng.uniform(0.05, 0.5, 3), rng.uniform(0.05, 0.5, 3)
        t2 = rng.normal(size=3)
        gap = np.maximum(np.abs(t2) - h1 - h2, 0)
        cases.append((body_box(h1), pin.SE3.Identity(), body_box(h2), pin.SE3(np.eye(3), t2), np.linalg.norm(gap)))
        R = rot()
        off = R @ np.array([rng.uniform(0.3, 1.0), 0, rng.uniform(-0.1, 0.1)])
        cases.append((body_cyl(0.1, 0.3), pin.SE3(R, np.zeros(3)), body_cyl(0.12, 0.2), pin.SE3(R, off), max(np.hypot(*(R.T @ off)[:2]) - 0.22, 0)))
        z = rng.uniform(0.3, 0.6)
        lat = rng.uniform(0, 0.09)
        cases.append((body_cyl(0.1, 0.25), pin.SE3(R, np.zeros(3)), body_sphere(0.03), pin.SE3(np.eye(3), R @ np.array([lat, 0, z])), z - 0.25 - 0.03))
        for b1, T1, b2, T2, want in cases:
            lo, hi, _, _, _ = exact_distance(ExactShape(b1, T1), ExactShape(b2, T2))
            if not (hi - lo <= mp.mpf("1e-15") and abs(float(hi) - want) <= 1e-13):
                raise SystemExit(f"self-test: {b1['kind']}/{b2['kind']} exact [{lo}, {hi}], closed form {want}")
            worst = max(worst, abs(float(hi) - want))

    def segment_segment(p, q, r, s):
        # Closest distance between segments pq and rs, by the clamped closed form over the
        # parameter square's interior and its four edges.
        best = min(point_segment(p, r, s), point_segment(q, r, s), point_segment(r, p, q), point_segment(s, p, q))
        d1, d2, w = q - p, s - r, p - r
        a, b, c, d, e = d1 @ d1, d1 @ d2, d2 @ d2, d1 @ w, d2 @ w
        den = a * c - b * b
        if den > 1e-14 * a * c:
            t, u = (b * e - c * d) / den, (a * e - b * d) / den
            if 0 <= t <= 1 and 0 <= u <= 1:
                best = min(best, np.linalg.norm(p + t * d1 - r - u * d2))
        return best

    def point_segment(x, a, b):
        t = np.clip((x - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
        return np.linalg.norm(x - a - t * (b - a))

    def point_triangle(x, a, b, c):
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n)
        y = x - ((x - a) @ n) * n
        inside = all(np.cross(v - u, y - u) @ n >= 0 for u, v in ((a, b), (b, c), (c, a)))
        if inside:
            return abs((x - a) @ n)
        return min(point_segment(x, a, b), point_segment(x, b, c), point_segment(x, c, a))

    for _ in range(n // 4):
        P = rng.normal(size=(12, 3)) * 0.2
        Q = rng.normal(size=(12, 3)) * 0.2 + rng.normal(size=3) * 3

        def faces(X):
            # Triangles of the hull: triples with every other point on one side.
            out = []
            for i, j, k in itertools.combinations(range(len(X)), 3):
                nrm = np.cross(X[j] - X[i], X[k] - X[i])
                side = (X - X[i]) @ nrm
                if np.all(side <= 1e-12) or np.all(side >= -1e-12):
                    out.append((i, j, k))
            return out

        fa, fb = faces(P), faces(Q)
        ea = {tuple(sorted(e)) for f in fa for e in itertools.combinations(f, 2)}
        eb = {tuple(sorted(e)) for f in fb for e in itertools.combinations(f, 2)}
        brute = min(
            min(point_triangle(x, *Q[list(f)]) for x in P for f in fb),
            min(point_triangle(x, *P[list(f)]) for x in Q for f in fa),
            min(segment_segment(P[i], P[j], Q[k], Q[l]) for i, j in ea for k, l in eb),
        )
        lo, hi, _, _, _ = exact_distance(
            ExactShape({"kind": "hull", "points": P}, pin.SE3.Identity()), ExactShape({"kind": "hull", "points": Q}, pin.SE3.Identity())
        )
        if not (hi - lo <= mp.mpf("1e-15") and abs(float(hi) - brute) <= 1e-12):
            raise SystemExit(f"self-test: hull/hull exact [{lo}, {hi}], brute force {brute}")
        worst = max(worst, abs(float(hi) - brute))
    print(f"self-test passed: exact distance within {worst:.1e} m of closed forms and brute force", file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cells", default="ur5_pair,panda_pair,baxter")
    ap.add_argument("--random", type=int, default=200)
    ap.add_argument("--near", type=int, default=50)
    ap.add_argument("--seed", type=int, default=20261216)
    ap.add_argument("--out", default=os.path.join(REPO, "tests", "data", "reference"))
    ap.add_argument("--self-test-only", action="store_true", help="check the exact distance and stop")
    args = ap.parse_args()
    self_test(np.random.default_rng(args.seed))
    if args.self_test_only:
        return
    os.makedirs(args.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as pkg_tmp:
        for i, name in enumerate(args.cells.split(",")):
            ref = make_cell(os.path.join(REPO, "cells", f"{name}.toml"), args.random, args.near, args.seed + i, pkg_tmp)
            path = os.path.join(args.out, f"{name}.json")
            with open(path, "w") as f:
                json.dump(ref, f, separators=(",", ":"))
                f.write("\n")
            print(f"wrote {path} ({os.path.getsize(path) / 1e6:.2f} MB)", file=sys.stderr)


if __name__ == "__main__":
    main()
