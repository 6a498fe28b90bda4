"""Seeded problem generators: paper, random, singular, infeasible, trajectory.

Every problem draws from its own generator seeded by sha256(f"{seed}:{set}:{i}"), so the
i-th problem of a set depends only on (seed, set, i, its finger count): the same on every
machine, whatever the count asked for, and no global random state is touched.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from gfobench.errors import GfobenchError
from gfobench.problems import paper
from gfobench.problems.contact import Contact, ContactModel
from gfobench.problems.infeasible import infeasible_grasp, infeasible_kind
from gfobench.problems.near_singular import near_singular_set
from gfobench.problems.problem import GraspProblem
from gfobench.problems.sampling import (
    ATTEMPTS,
    FPC,
    MU_RANGE,
    PCWF,
    SFCE,
    SIZE_RANGE,
    gravity_wrench,
    make_contact,
    problem_name,
    rng_for,
    robust_closure,
    sample_mu,
    sample_mu_t,
    tilt,
    unit_vector,
)
from gfobench.problems.surfaces import Box, Cylinder, Ellipsoid, Sphere, SurfacePoint
from gfobench.problems.trajectory import trajectory

SETS = ("paper", "random", "singular", "infeasible", "trajectory", "scaling", "near-singular")
#: contacts of the scaling set's grasps (time per solve against contacts)
SCALING_CONTACTS = (3, 4, 6, 8, 12, 16, 24, 30)
FINGERS = (2, 3, 4, 5, 6)
MAX_CONTACTS = 30
DEFAULT_COUNT = {"paper": 2, "random": 50, "singular": 20, "infeasible": 20, "trajectory": 81,
                 "scaling": 16, "near-singular": 4}
def _random_object(rng: np.random.Generator):
    """A sphere, box, cylinder or ellipsoid of random size, and its largest half extent."""
    kind = int(rng.integers(4))
    if kind == 0:
        s = Sphere(float(rng.uniform(*SIZE_RANGE)))
        return s, s.radius
    if kind == 1:
        half = tuple(float(v) for v in rng.uniform(*SIZE_RANGE, size=3))
        return Box(half), max(half)  # type: ignore[arg-type]
    if kind == 2:
        r, hh = (float(v) for v in rng.uniform(*SIZE_RANGE, size=2))
        return Cylinder(r, hh), max(r, hh)
    a = tuple(float(v) for v in rng.uniform(*SIZE_RANGE, size=3))
    return Ellipsoid(a), max(a)  # type: ignore[arg-type]


def _exit_point(surface, p: np.ndarray, d: np.ndarray) -> SurfacePoint:
    """Where the ray p + s d (s > 0, from the surface into the object) leaves it again."""
    if isinstance(surface, (Sphere, Ellipsoid)):
        a = np.full(3, surface.radius) if isinstance(surface, Sphere) else np.asarray(surface.axes)
        pa, da = p / a, d / a
        s = -2.0 * (pa @ da) / (da @ da)
        q = p + s * d
        if isinstance(surface, Sphere):
            u = math.asin(max(-1.0, min(1.0, q[2] / surface.radius)))
            return surface.point(u, math.atan2(-q[1], q[0]))
        out = q / a**2
        return SurfacePoint(q, -out / np.linalg.norm(out))
    if isinstance(surface, Box):
        h = np.asarray(surface.half)
        with np.errstate(divide="ignore", invalid="ignore"):
            s_axes = np.where(np.abs(d) > 1e-12, (np.sign(d) * h - p) / d, np.inf)
        j = int(np.argmin(s_axes))
        q = p + s_axes[j] * d
        n = np.zeros(3)
        n[j] = -np.sign(d[j])
        return SurfacePoint(q, n)
    r, h = surface.radius, surface.half_height
    a2 = d[0] ** 2 + d[1] ** 2
    s_side = np.inf
    if a2 > 1e-12:
        b = p[0] * d[0] + p[1] * d[1]
        c = p[0] ** 2 + p[1] ** 2 - r * r
        s_side = (-b + math.sqrt(max(b * b - a2 * c, 0.0))) / a2
    s_cap = (math.copysign(h, d[2]) - p[2]) / d[2] if abs(d[2]) > 1e-12 else np.inf
    if s_cap < s_side:
        q = p + s_cap * d
        return SurfacePoint(q, np.array([0.0, 0.0, -math.copysign(1.0, d[2])]))
    q = p + s_side * d
    return SurfacePoint(q, -np.array([q[0], q[1], 0.0]) / math.hypot(q[0], q[1]))


# -- random ----------------------------------------------------------------------------
def _random_models(rng: np.random.Generator, k: int) -> list[ContactModel]:
    if k == 2:  # two hard fingers leave the rotation about their axis free
        return [SFCE, SFCE]
    return [(FPC, PCWF, SFCE)[int(rng.choice(3, p=(0.15, 0.55, 0.30)))] for _ in range(k)]


def _sample_points(surface, k: int, size: float, rng: np.random.Generator,
                   mu: list[float]) -> list[SurfacePoint] | None:
    """k surface points at least a minimum distance apart (two fingers: nearly opposite)."""
    if k == 2:
        first = surface.sample(rng)
        d = tilt(first.normal, float(rng.uniform(0, 0.8)) * math.atan(min(mu)), rng)
        return [first, _exit_point(surface, first.position, d)]
    d_min = min(0.15, 0.5 / math.sqrt(k)) * size
    points: list[SurfacePoint] = []
    for _ in range(50 * k):
        sp = surface.sample(rng)
        if all(np.linalg.norm(sp.position - q.position) >= d_min for q in points):
            points.append(sp)
            if len(points) == k:
                return points
    return None


def random_grasp(rng: np.random.Generator, k: int, name: str) -> GraspProblem:
    """A force-closure grasp of k fingers on a random object with mixed contact models."""
    for _ in range(ATTEMPTS):
        surface, size = _random_object(rng)
        models = _random_models(rng, k)
        mu = [sample_mu(rng) for _ in range(k)]
        mu_t = [sample_mu_t(rng) for _ in range(k)]
        points = _sample_points(surface, k, size, rng, mu)
        if points is None:
            continue
        contacts = [make_contact(sp, m, a, b, j)
                    for j, (sp, m, a, b) in enumerate(zip(points, models, mu, mu_t, strict=True))]
        problem = GraspProblem(tuple(contacts), gravity_wrench(rng, size), None, name)
        if robust_closure(problem):
            return problem
    raise GfobenchError(f"{name}: no force-closure grasp found in {ATTEMPTS} draws")


# -- singular --------------------------------------------------------------------------
def _balanced_normals(rng: np.random.Generator, k: int) -> tuple[np.ndarray, np.ndarray]:
    """k unit normals n_i and mu_i in MU_RANGE with sum n_i / mu_i = 0."""
    lo, hi = MU_RANGE
    while True:
        v = rng.normal(size=(k, 3))
        v /= np.linalg.norm(v, axis=1)[:, None]
        v *= rng.uniform(1.0, hi / lo, size=k)[:, None]
        v -= v.mean(axis=0)  # now sum v_i = 0
        length = np.linalg.norm(v, axis=1)
        if length.min() > 0 and length.max() / length.min() <= hi / lo:
            break
    scale = rng.uniform(lo * length.max(), hi * length.min())
    return v / length[:, None], scale / length


def _singular_sphere(rng: np.random.Generator, k: int) -> tuple[list[Contact], float]:
    """A sphere grasp with sum n_i / mu_i = 0: the identity is an internal force."""
    radius = float(rng.uniform(*SIZE_RANGE))
    normals, mu = _balanced_normals(rng, k)
    models = [SFCE if rng.uniform() < 0.4 else PCWF for _ in range(k)]
    contacts = [Contact.create(-radius * n, n, m.value, float(a), sample_mu_t(rng) if m is SFCE
                               else None, index=j)
                for j, (n, a, m) in enumerate(zip(normals, mu, models, strict=True))]
    return contacts, radius


def _antipodal_pairs(rng: np.random.Generator, k: int) -> tuple[list[Contact], float]:
    """k / 2 antipodal pairs on a sphere, one model and mu per pair, the first pair soft."""
    radius = float(rng.uniform(*SIZE_RANGE))
    contacts: list[Contact] = []
    for pair in range(k // 2):
        d = unit_vector(rng)
        m = SFCE if pair == 0 or rng.uniform() < 0.5 else PCWF
        mu, mu_t = sample_mu(rng), sample_mu_t(rng) if m is SFCE else None
        for n in (d, -d):
            contacts.append(Contact.create(-radius * n, n, m.value, mu, mu_t,
                                           index=len(contacts)))
    return contacts, radius


def singular_grasp(rng: np.random.Generator, k: int, name: str) -> GraspProblem:
    """A force-closure grasp whose HTL phase I is singular (conventions.md section 3)."""
    if k < 3:
        raise GfobenchError(f"{name}: singular grasps have 3 or more fingers, not {k}")
    for _ in range(ATTEMPTS):
        if k % 2 == 0 and rng.uniform() < 0.5:
            contacts, size = _antipodal_pairs(rng, k)
        else:
            contacts, size = _singular_sphere(rng, k)
        problem = GraspProblem(tuple(contacts), gravity_wrench(rng, size), None, name)
        if problem.singular and robust_closure(problem):
            return problem
    raise GfobenchError(f"{name}: no singular force-closure grasp found in {ATTEMPTS} draws")


# -- entry point -----------------------------------------------------------------------
def generate(set_name: str, count: int | None = None, seed: int = 0,
             fingers: Sequence[int] = FINGERS) -> list[GraspProblem]:
    """``count`` problems of a set; problem i has ``fingers[i % len(fingers)]`` fingers.

    ``scaling``: force-closure grasps of ``SCALING_CONTACTS`` contacts (``fingers``
    ignored).  ``near-singular``: ``count`` singular grasps, each at every distance of
    ``near_singular.DISTANCES``, and the trajectory's last second.
    """
    if set_name not in SETS:
        raise GfobenchError(f"unknown problem set {set_name!r}: one of {', '.join(SETS)}")
    count = DEFAULT_COUNT[set_name] if count is None else int(count)
    if count < 0:
        raise GfobenchError(f"count must be >= 0, got {count}")
    if set_name == "paper":
        return paper.paper_set()[:count]
    if set_name == "trajectory":
        traj = trajectory()
        steps = np.unique(np.linspace(0, len(traj) - 1, count).round().astype(int))
        return [traj.problem(int(s)) for s in steps] if count else []
    if set_name == "near-singular":
        bases = [singular_grasp(rng_for(seed, set_name, i), (3, 4)[i % 2],
                                problem_name("singular", (3, 4)[i % 2], i)) for i in range(count)]
        return near_singular_set(bases)
    fingers = _set_fingers(set_name, fingers)
    return [_indexed(set_name, i, seed, fingers) for i in range(count)]


#: the sets whose problems are drawn one by one: problem i alone is ``generate_one``
INDEXED_SETS = ("random", "singular", "infeasible", "scaling")


def generate_one(set_name: str, index: int, seed: int = 0,
                 fingers: Sequence[int] = FINGERS) -> GraspProblem:
    """Problem ``index`` of ``generate(set_name, count, seed, fingers)`` (any count above
    ``index``), drawn alone: e.g. on a worker of a distributed run."""
    if set_name not in INDEXED_SETS:
        raise GfobenchError(f"{set_name}: not drawn problem by problem; one of "
                            f"{', '.join(INDEXED_SETS)}")
    if index < 0:
        raise GfobenchError(f"index must be >= 0, got {index}")
    return _indexed(set_name, int(index), seed, _set_fingers(set_name, fingers))


def _set_fingers(set_name: str, fingers: Sequence[int]) -> tuple[int, ...]:
    if set_name == "scaling":
        fingers = SCALING_CONTACTS
    fingers = tuple(int(k) for k in fingers)
    low = 3 if set_name == "singular" else 2
    if set_name == "singular":  # 2-finger counts are dropped: singular grasps have 3 or more
        fingers = tuple(k for k in fingers if k >= low)
    if not fingers or not all(low <= k <= MAX_CONTACTS for k in fingers):
        raise GfobenchError(f"{set_name}: fingers must be in {low}..{MAX_CONTACTS}, "
                            f"got {fingers}")
    return fingers


def _indexed(set_name: str, i: int, seed: int, fingers: tuple[int, ...]) -> GraspProblem:
    k = fingers[i % len(fingers)]
    rng, name = rng_for(seed, set_name, i), problem_name(set_name, k, i)
    if set_name in ("random", "scaling"):
        return random_grasp(rng, k, name)
    if set_name == "singular":
        return singular_grasp(rng, k, name)
    return infeasible_grasp(rng, k, name, infeasible_kind(k, i))
