"""Grasps that cannot hold their wrench, each with a known separating wrench direction."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from gfobench.errors import GfobenchError
from gfobench.problems.contact import Contact
from gfobench.problems.problem import GraspProblem
from gfobench.problems.sampling import (
    FPC,
    GRAVITY,
    MASS_RANGE,
    PCWF,
    SFCE,
    SIZE_RANGE,
    make_contact,
    rotate_grasp,
    sample_mu,
    sample_mu_t,
    tilt,
    unit_vector,
)
from gfobench.problems.surfaces import SurfacePoint

INFEASIBLE_KINDS = ("pull", "slip", "frictionless-torque", "twist")


def _one_sided(rng: np.random.Generator, k: int, flat: bool):
    """k contacts pushing along +z: on a box's bottom face, or on a sphere's bottom cap.

    Every force in their cones has f_z >= 0 (on the cap: normals within
    pi/2 - atan(mu_max) of +z), and on the flat face |f_xy| <= mu_max f_z.
    """
    models = [(FPC, PCWF, SFCE)[int(rng.choice(3, p=(0.2, 0.5, 0.3)))] for _ in range(k)]
    mu = [sample_mu(rng) for _ in range(k)]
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
            n = tilt(np.array([0.0, 0.0, 1.0]), float(rng.uniform(0, beta)), rng)
            points.append(SurfacePoint(-size * n, n))
    contacts = [make_contact(sp, m, a, sample_mu_t(rng), j)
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
            along = unit_vector(rng)[:2]
            along /= np.linalg.norm(along)
            f = np.array([*(rng.uniform(1.5, 3.0) * max(mu_max, 0.2) * weight * along), weight])
        wrench = np.concatenate((f, torque))
    elif kind == "frictionless-torque":
        size = float(rng.uniform(*SIZE_RANGE))
        normals = [unit_vector(rng) for _ in range(k)]
        contacts = [Contact.create(-size * n, n, "FPC", index=j) for j, n in enumerate(normals)]
        torque = weight * size * rng.uniform(0.2, 1.0) * unit_vector(rng)
        wrench = np.concatenate((-weight * unit_vector(rng), torque))
    elif kind == "twist":
        if k != 2:
            raise GfobenchError(f"{name}: the twist kind has 2 fingers, not {k}")
        size = float(rng.uniform(*SIZE_RANGE))
        axis = unit_vector(rng)
        mu = sample_mu(rng)
        contacts = [Contact.create(-size * n, n, "PCWF", mu, index=j)
                    for j, n in enumerate((axis, -axis))]
        torque = weight * size * rng.uniform(0.2, 1.0) * (axis + 0.3 * unit_vector(rng))
        wrench = np.concatenate((-weight * unit_vector(rng), torque))
    else:
        raise GfobenchError(f"unknown infeasible kind {kind!r}: one of {INFEASIBLE_KINDS}")
    R = Rotation.random(random_state=rng).as_matrix()
    contacts, wrench = rotate_grasp(contacts, wrench, R)
    return GraspProblem(tuple(contacts), wrench, None, name)


def infeasible_kind(k: int, i: int) -> str:
    kinds = INFEASIBLE_KINDS if k == 2 else INFEASIBLE_KINDS[:3]
    return kinds[i % len(kinds)]
