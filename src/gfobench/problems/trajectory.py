"""The paper's rolling experiment (Section V.B) as a lazy sequence of grasps: the contact
kinematics a control step recomputes."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gfobench.errors import GfobenchError
from gfobench.problems import paper
from gfobench.problems.problem import GraspProblem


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
        return self.start + self.progress(step) * (self.end - self.start)

    def object_position(self, step: int) -> np.ndarray:
        """The object's translation along z (m) at a step."""
        return np.array([0.0, 0.0, self.travel * self.progress(step)])

    @property
    def wrench(self) -> np.ndarray:
        """f_o (constant: the object only translates)."""
        return paper.experiment_wrench(self.mass)

    def contact_arrays(self, step: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions, inward normals, tangents t1), (k, 3) each, at a step: the contact
        kinematics of a control step as arrays (the frames of ``paper.sphere_grasp``)."""
        uv = self.coords(step)
        cu, su, cv, sv = np.cos(uv[:, 0]), np.sin(uv[:, 0]), np.cos(uv[:, 1]), np.sin(uv[:, 1])
        p = self.radius * np.column_stack((cu * cv, -cu * sv, su))
        t1 = np.column_stack((-su * cv, su * sv, cu))
        t2 = np.column_stack((sv, cv, np.zeros_like(cv)))
        n = np.column_stack((t1[:, 1] * t2[:, 2] - t1[:, 2] * t2[:, 1],
                             t1[:, 2] * t2[:, 0] - t1[:, 0] * t2[:, 2],
                             t1[:, 0] * t2[:, 1] - t1[:, 1] * t2[:, 0]))
        return p, n, t1

    def problem(self, step: int) -> GraspProblem:
        """The grasp at a step: the contact kinematics a control step recomputes."""
        step = self._step(step)
        return paper.sphere_grasp(self.radius, [tuple(c) for c in self.coords(step)],
                                  paper.experiment_wrench(self.mass), f"trajectory-{step:05d}",
                                  mu=self.mu)


def trajectory(rate: float = 1000.0) -> Trajectory:
    return Trajectory(rate=rate)
