"""Seeded problem generators: paper, random, singular, infeasible, trajectory.

Every problem draws from its own generator seeded by sha256(f"{seed}:{set}:{i}"), so the
i-th problem of a set depends only on (seed, set, i, its finger count): the same on every
machine, whatever the count asked for, and no global random state is touched.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from gfobench.errors import GfobenchError
from gfobench.problems import paper
from gfobench.problems.closure import closure_margin
from gfobench.problems.contact import Contact, ContactModel
from gfobench.problems.problem import GraspProblem
from gfobench.problems.surfaces import Box, Cylinder, Ellipsoid, Sphere, SurfacePoint

SETS = ("paper", "random", "singular", "infeasible", "trajectory")
FINGERS = (2, 3, 4, 5, 6)
MAX_CONTACTS = 30
DEFAULT_COUNT = {"paper": 2, "random": 50, "singular": 20, "infeasible": 20, "trajectory": 81}
MIN_MARGIN = 0.02  # closure margin (closure.py) a generated force-closure grasp must exceed
MU_RANGE = (0.2, 1.0)
MU_TORSION_RANGE = (0.005, 0.03)  # m
MASS_RANGE = (0.05, 2.0)  # kg
SIZE_RANGE = (0.03, 0.12)  # m, radii and half extents
GRAVITY = paper.GRAVITY
_ATTEMPTS = 500

FPC, PCWF, SFCE = ContactModel.FPC, ContactModel.PCWF, ContactModel.SFCE


def rng_for(seed: int, set_name: str, i: int) -> np.random.Generator:
    """The generator of problem i of a set: sha256 of f"{seed}:{set_name}:{i}"."""
    digest = hashlib.sha256(f"{seed}:{set_name}:{i}".encode()).digest()
    return np.random.default_rng(int.from_bytes(digest[:16], "little"))


# -- shared pieces ---------------------------------------------------------------------
def _unit(rng: np.random.Generator) -> np.ndarray:
    d = rng.normal(size=3)
    return d / np.linalg.norm(d)


def _mu(rng: np.random.Generator) -> float:
    return float(rng.uniform(*MU_RANGE))


def _mu_t(rng: np.random.Generator) -> float:
    return float(rng.uniform(*MU_TORSION_RANGE))


def _contact(sp: SurfacePoint, model: ContactModel, mu: float, mu_t: float | None,
             index: int) -> Contact:
    return Contact.create(sp.position, sp.normal, model.value, mu if model is not FPC else None,
                          mu_t if model is SFCE else None, sp.tangent, index=index)


def _gravity_wrench(rng: np.random.Generator, size: float) -> np.ndarray:
    """f_o = (-m g, 0) for gravity in a random direction of O, plus a random disturbance."""
    weight = rng.uniform(*MASS_RANGE) * GRAVITY
    f = -weight * _unit(rng) + 0.2 * weight * rng.normal(size=3) / math.sqrt(3)
    m = 0.1 * weight * size * rng.normal(size=3) / math.sqrt(3)
    return np.concatenate((f, m))


def _random_object(rng: np.random.Generator):
    """A sphere, box, cylinder or ellipsoid of random size, and its largest half extent."""
    kind = int(rng.integers(4))
    if kind == 0:
        s = Sphere(float(rng.uniform(*SIZE_RANGE)))
        return s, s.radius
    if kind == 1:
        h = tuple(float(v) for v in rng.uniform(*SIZE_RANGE, size=3))
        return Box(h), max(h)  # type: ignore[arg-type]
    if kind == 2:
        r, h = (float(v) for v in rng.uniform(*SIZE_RANGE, size=2))
        return Cylinder(r, h), max(r, h)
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


def _tilt(n: np.ndarray, angle: float, rng: np.random.Generator) -> np.ndarray:
    """A unit vector at ``angle`` from n, in a random direction."""
    w = _unit(rng)
    w -= (w @ n) * n
    w /= np.linalg.norm(w)
    return math.cos(angle) * n + math.sin(angle) * w


def _rotate(contacts: list[Contact], wrench: np.ndarray, R: np.ndarray):
    """The same grasp seen in a rotated object frame."""
    out = [Contact.create(R @ c.position, R @ c.normal, c.model.value,
                          c.mu if c.model is not FPC else None, c.mu_torsion,
                          None if c.tangent is None else R @ c.tangent, index=i)
           for i, c in enumerate(contacts)]
    return out, np.concatenate((R @ wrench[:3], R @ wrench[3:]))


def _robust_closure(problem: GraspProblem) -> bool:
    return problem.rank_G == 6 and closure_margin(problem) > MIN_MARGIN


def _name(set_name: str, k: int, i: int) -> str:
    return f"{set_name}-{k}f-{i:03d}"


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
        d = _tilt(first.normal, float(rng.uniform(0, 0.8)) * math.atan(min(mu)), rng)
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
    for _ in range(_ATTEMPTS):
        surface, size = _random_object(rng)
        models = _random_models(rng, k)
        mu = [_mu(rng) for _ in range(k)]
        mu_t = [_mu_t(rng) for _ in range(k)]
        points = _sample_points(surface, k, size, rng, mu)
        if points is None:
            continue
        contacts = [_contact(sp, m, a, b, j)
                    for j, (sp, m, a, b) in enumerate(zip(points, models, mu, mu_t, strict=True))]
        problem = GraspProblem(tuple(contacts), _gravity_wrench(rng, size), None, name)
        if _robust_closure(problem):
            return problem
    raise GfobenchError(f"{name}: no force-closure grasp found in {_ATTEMPTS} draws")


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
    contacts = [Contact.create(-radius * n, n, m.value, float(a), _mu_t(rng) if m is SFCE
                               else None, index=j)
                for j, (n, a, m) in enumerate(zip(normals, mu, models, strict=True))]
    return contacts, radius


def _antipodal_pairs(rng: np.random.Generator, k: int) -> tuple[list[Contact], float]:
    """k / 2 antipodal pairs on a sphere, one model and mu per pair, the first pair soft."""
    radius = float(rng.uniform(*SIZE_RANGE))
    contacts: list[Contact] = []
    for pair in range(k // 2):
        d = _unit(rng)
        m = SFCE if pair == 0 or rng.uniform() < 0.5 else PCWF
        mu, mu_t = _mu(rng), _mu_t(rng) if m is SFCE else None
        for n in (d, -d):
            contacts.append(Contact.create(-radius * n, n, m.value, mu, mu_t,
                                           index=len(contacts)))
    return contacts, radius


def singular_grasp(rng: np.random.Generator, k: int, name: str) -> GraspProblem:
    """A force-closure grasp whose HTL phase I is singular (conventions.md section 3)."""
    if k < 3:
        raise GfobenchError(f"{name}: singular grasps have 3 or more fingers, not {k}")
    for _ in range(_ATTEMPTS):
        if k % 2 == 0 and rng.uniform() < 0.5:
            contacts, size = _antipodal_pairs(rng, k)
        else:
            contacts, size = _singular_sphere(rng, k)
        problem = GraspProblem(tuple(contacts), _gravity_wrench(rng, size), None, name)
        if problem.singular and _robust_closure(problem):
            return problem
    raise GfobenchError(f"{name}: no singular force-closure grasp found in {_ATTEMPTS} draws")


# -- infeasible ------------------------------------------------------------------------
INFEASIBLE_KINDS = ("pull", "slip", "frictionless-torque", "twist")


def _one_sided(rng: np.random.Generator, k: int, flat: bool):
    """k contacts pushing along +z: on a box's bottom face, or on a sphere's bottom cap.

    Every force in their cones has f_z >= 0 (on the cap: normals within
    pi/2 - atan(mu_max) of +z), and on the flat face |f_xy| <= mu_max f_z.
    """
    models = [(FPC, PCWF, SFCE)[int(rng.choice(3, p=(0.2, 0.5, 0.3)))] for _ in range(k)]
    mu = [_mu(rng) for _ in range(k)]
    mu_max = max(a for a, m in zip(mu, models, strict=True) if m is not FPC) if any(
        m is not FPC for m in models) else 0.0
    size = float(rng.uniform(*SIZE_RANGE))
    points = []
    for _ in range(k):
        if flat:
            xy = rng.uniform(-0.8, 0.8, size=2) * size
            points.append(SurfacePoint(np.array([xy[0], xy[1], -0.5 * size]),
                                       np.array([0.0, 0.0, 1.0])))
        else:
            beta = 0.8 * (math.pi / 2 - math.atan(mu_max))
            n = _tilt(np.array([0.0, 0.0, 1.0]), float(rng.uniform(0, beta)), rng)
            points.append(SurfacePoint(-size * n, n))
    contacts = [_contact(sp, m, a, _mu_t(rng), j)
                for j, (sp, m, a) in enumerate(zip(points, models, mu, strict=True))]
    return contacts, size, mu_max


def infeasible_grasp(rng: np.random.Generator, k: int, name: str, kind: str) -> GraspProblem:
    """A grasp that cannot hold its wrench, with a separating wrench direction w:
    w^T G x <= 0 for every x in the friction cones, w^T f_o > 0.

    pull: one-sided contacts and a wrench pulling away from them (w = -e_z);
    slip: contacts on a flat face and a sideways force > 1.5 mu_max f_z
    (w = (u_xy, -mu_max, 0)); frictionless-torque: FPC contacts on a sphere (all forces
    through the centre) and a torque (w = (0, tau)); twist: two hard (PCWF) fingers on a
    sphere's diameter and a torque about it (w = (0, axis)).
    """
    weight = rng.uniform(*MASS_RANGE) * GRAVITY
    if kind in ("pull", "slip"):
        contacts, size, mu_max = _one_sided(rng, k, flat=kind == "slip")
        torque = 0.05 * weight * size * rng.normal(size=3)
        if kind == "pull":
            f = np.array([*(0.3 * weight * rng.normal(size=2)), -weight])
        else:
            along = _unit(rng)[:2]
            along /= np.linalg.norm(along)
            f = np.array([*(rng.uniform(1.5, 3.0) * max(mu_max, 0.2) * weight * along), weight])
        wrench = np.concatenate((f, torque))
    elif kind == "frictionless-torque":
        size = float(rng.uniform(*SIZE_RANGE))
        normals = [_unit(rng) for _ in range(k)]
        contacts = [Contact.create(-size * n, n, "FPC", index=j) for j, n in enumerate(normals)]
        torque = weight * size * rng.uniform(0.2, 1.0) * _unit(rng)
        wrench = np.concatenate((-weight * _unit(rng), torque))
    elif kind == "twist":
        if k != 2:
            raise GfobenchError(f"{name}: the twist kind has 2 fingers, not {k}")
        size = float(rng.uniform(*SIZE_RANGE))
        axis = _unit(rng)
        mu = _mu(rng)
        contacts = [Contact.create(-size * n, n, "PCWF", mu, index=j)
                    for j, n in enumerate((axis, -axis))]
        torque = weight * size * rng.uniform(0.2, 1.0) * (axis + 0.3 * _unit(rng))
        wrench = np.concatenate((-weight * _unit(rng), torque))
    else:
        raise GfobenchError(f"unknown infeasible kind {kind!r}: one of {INFEASIBLE_KINDS}")
    R = Rotation.random(random_state=rng).as_matrix()
    contacts, wrench = _rotate(contacts, wrench, R)
    return GraspProblem(tuple(contacts), wrench, None, name)


def _infeasible_kind(k: int, i: int) -> str:
    kinds = INFEASIBLE_KINDS if k == 2 else INFEASIBLE_KINDS[:3]
    return kinds[i % len(kinds)]


# -- trajectory ------------------------------------------------------------------------
def _wrap(a: np.ndarray | float) -> np.ndarray:
    """Angles to (-pi, pi]."""
    return -((np.pi - np.asarray(a, float)) % (2 * np.pi) - np.pi)


def symmetric_targets(v: np.ndarray) -> np.ndarray:
    """Three points 2 pi / 3 apart, in the contacts' cyclic order, reached with the least
    total travel sum |dv_i| (a circular median); returned next to v (no wrap-around)."""
    v = np.asarray(v, float)
    slot = np.empty(len(v), int)
    slot[np.argsort(v % (2 * np.pi), kind="stable")] = np.arange(len(v))
    spacing = 2 * np.pi / len(v)
    a = _wrap(v - spacing * slot)
    travel = [np.abs(_wrap(theta - a)).sum() for theta in a]
    theta = a[int(np.argmin(travel))]
    return v + _wrap(theta + spacing * slot - v)


def quintic(tau: np.ndarray | float) -> np.ndarray:
    """s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5: 0 -> 1, zero velocity and acceleration at ends."""
    t = np.clip(np.asarray(tau, float), 0.0, 1.0)
    return t**3 * (10 - 15 * t + 6 * t * t)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """The paper's rolling run (Section V.B) as a lazy sequence of grasps.

    The contacts roll along u = 0 from ``start`` to ``end`` while the object moves
    ``travel`` along z in ``duration`` s, both on the same quintic profile, sampled at
    ``rate`` Hz (steps 0..len-1, the last at t = duration).  The object only translates,
    so the wrench in O stays f_o = (0, 0, -m g, 0, 0, 0).
    """

    start: np.ndarray = field(default_factory=lambda: np.array(paper.EXPERIMENT_COORDS))
    end: np.ndarray | None = None
    rate: float = 1000.0
    duration: float = 8.0
    travel: float = 0.100
    radius: float = paper.EXPERIMENT_RADIUS
    mass: float = paper.EXPERIMENT_MASS
    mu: float = paper.MU

    def __post_init__(self) -> None:
        start = np.array(self.start, dtype=float)
        object.__setattr__(self, "start", start)
        if self.end is None:
            end = np.column_stack((start[:, 0], symmetric_targets(start[:, 1])))
            object.__setattr__(self, "end", end)
        if not (self.rate > 0 and self.duration > 0):
            raise GfobenchError("trajectory: rate and duration must be > 0")

    def __len__(self) -> int:
        return int(round(self.duration * self.rate)) + 1

    @property
    def times(self) -> np.ndarray:
        return np.arange(len(self)) / self.rate

    def _step(self, step: int) -> int:
        n = len(self)
        if not -n <= step < n:
            raise IndexError(f"trajectory step {step} out of range 0..{n - 1}")
        return step % n

    def progress(self, step: int) -> float:
        """s(t) in [0, 1] at a step."""
        return float(quintic(self._step(step) / (len(self) - 1)))

    def coords(self, step: int) -> np.ndarray:
        """(k, 2) contact coordinates (u, v) at a step."""
        return self.start + self.progress(step) * (self.end - self.start)  # type: ignore[operator]

    def object_position(self, step: int) -> np.ndarray:
        """The object's translation along z (m) at a step."""
        return np.array([0.0, 0.0, self.travel * self.progress(step)])

    def problem(self, step: int) -> GraspProblem:
        """The grasp at a step: the contact kinematics a control step recomputes."""
        step = self._step(step)
        return paper.sphere_grasp(self.radius, [tuple(c) for c in self.coords(step)],
                                  paper.experiment_wrench(self.mass), f"trajectory-{step:05d}",
                                  mu=self.mu)


def trajectory(rate: float = 1000.0) -> Trajectory:
    return Trajectory(rate=rate)


# -- entry point -----------------------------------------------------------------------
def generate(set_name: str, count: int | None = None, seed: int = 0,
             fingers: Sequence[int] = FINGERS) -> list[GraspProblem]:
    """``count`` problems of a set; problem i has ``fingers[i % len(fingers)]`` fingers."""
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
    fingers = tuple(int(k) for k in fingers)
    low = 3 if set_name == "singular" else 2
    if set_name == "singular":  # 2-finger counts are dropped: singular grasps have 3 or more
        fingers = tuple(k for k in fingers if k >= low)
    if not fingers or not all(low <= k <= MAX_CONTACTS for k in fingers):
        raise GfobenchError(f"{set_name}: fingers must be in {low}..{MAX_CONTACTS}, "
                            f"got {fingers}")
    out = []
    for i in range(count):
        k = fingers[i % len(fingers)]
        rng, name = rng_for(seed, set_name, i), _name(set_name, k, i)
        if set_name == "random":
            out.append(random_grasp(rng, k, name))
        elif set_name == "singular":
            out.append(singular_grasp(rng, k, name))
        else:
            out.append(infeasible_grasp(rng, k, name, _infeasible_kind(k, i)))
    return out
