"""What every generator draws from: seeded random streams, friction coefficients, masses,
sizes, contacts and rotated copies of a grasp."""

from __future__ import annotations

import hashlib
import math

import numpy as np

from gfobench.problems import paper
from gfobench.problems.closure import closure_margin
from gfobench.problems.contact import Contact, ContactModel
from gfobench.problems.problem import GraspProblem
from gfobench.problems.surfaces import SurfacePoint

MIN_MARGIN = 0.02  # closure margin (closure.py) a generated force-closure grasp must exceed
MU_RANGE = (0.2, 1.0)
MU_TORSION_RANGE = (0.005, 0.03)  # m
MASS_RANGE = (0.05, 2.0)  # kg
SIZE_RANGE = (0.03, 0.12)  # m, radii and half extents
GRAVITY = paper.GRAVITY
ATTEMPTS = 500  # draws before a generator gives up

FPC, PCWF, SFCE = ContactModel.FPC, ContactModel.PCWF, ContactModel.SFCE



def rng_for(seed: int, set_name: str, i: int) -> np.random.Generator:
    """The generator of problem i of a set: sha256 of f"{seed}:{set_name}:{i}"."""
    digest = hashlib.sha256(f"{seed}:{set_name}:{i}".encode()).digest()
    return np.random.default_rng(int.from_bytes(digest[:16], "little"))


def unit_vector(rng: np.random.Generator) -> np.ndarray:
    d = rng.normal(size=3)
    return d / np.linalg.norm(d)


def sample_mu(rng: np.random.Generator) -> float:
    return float(rng.uniform(*MU_RANGE))


def sample_mu_t(rng: np.random.Generator) -> float:
    return float(rng.uniform(*MU_TORSION_RANGE))


def make_contact(sp: SurfacePoint, model: ContactModel, mu: float, mu_t: float | None,
             index: int) -> Contact:
    return Contact.create(sp.position, sp.normal, model.value, mu if model is not FPC else None,
                          mu_t if model is SFCE else None, sp.tangent, index=index)


def gravity_wrench(rng: np.random.Generator, size: float) -> np.ndarray:
    """f_o = (-m g, 0) for gravity in a random direction of O, plus a random disturbance."""
    weight = rng.uniform(*MASS_RANGE) * GRAVITY
    f = -weight * unit_vector(rng) + 0.2 * weight * rng.normal(size=3) / math.sqrt(3)
    m = 0.1 * weight * size * rng.normal(size=3) / math.sqrt(3)
    return np.concatenate((f, m))


def tilt(n: np.ndarray, angle: float, rng: np.random.Generator) -> np.ndarray:
    """A unit vector at ``angle`` from n, in a random direction."""
    w = unit_vector(rng)
    w -= (w @ n) * n
    w /= np.linalg.norm(w)
    return math.cos(angle) * n + math.sin(angle) * w


def rotate_grasp(contacts: list[Contact], wrench: np.ndarray, R: np.ndarray):
    """The same grasp seen in a rotated object frame."""
    out = [Contact.create(R @ c.position, R @ c.normal, c.model.value,
                          c.mu if c.model is not FPC else None, c.mu_torsion,
                          None if c.tangent is None else R @ c.tangent, index=i)
           for i, c in enumerate(contacts)]
    return out, np.concatenate((R @ wrench[:3], R @ wrench[3:]))


def robust_closure(problem: GraspProblem) -> bool:
    return problem.rank_G == 6 and closure_margin(problem) > MIN_MARGIN


def problem_name(set_name: str, k: int, i: int) -> str:
    return f"{set_name}-{k}f-{i:03d}"
