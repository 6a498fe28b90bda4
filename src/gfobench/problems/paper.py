"""The paper's grasps: Example 1 (with its printed V) and the Section V experiment."""

from __future__ import annotations

import numpy as np

from gfobench.problems.contact import Contact, ContactModel
from gfobench.problems.problem import GraspProblem
from gfobench.problems.surfaces import Sphere

MU = 0.5  # makes the paper's D0, D1, D2 come out (conventions.md section 6)
GRAVITY = 9.81


def sphere_grasp(
    radius: float,
    coords: list[tuple[float, float]],
    wrench: np.ndarray,
    name: str,
    model: ContactModel = ContactModel.PCWF,
    mu: float = MU,
) -> GraspProblem:
    """Contacts at the sphere's (u, v) coordinates with the paper's contact frames."""
    sphere = Sphere(radius)
    contacts = []
    for u, v in coords:
        sp = sphere.point(u, v)
        contacts.append(Contact(sp.position, sp.normal, model, mu, None, sp.tangent))
    return GraspProblem(tuple(contacts), wrench, None, name)


def example1() -> GraspProblem:
    """Example 1: three PCWF fingers on a sphere of radius 0.1 m holding 10 N."""
    coords = [(0.0, 2 * np.pi / 3), (0.0, 0.0), (0.0, -2 * np.pi / 3)]
    return sphere_grasp(0.1, coords, np.array([0, 0, -10.0, 0, 0, 0]), "example1")


def example1_paper_V() -> np.ndarray:
    """The null-space basis printed in Example 1 (not orthonormal)."""
    a, b = np.sqrt(3) / 20, 0.15  # the printed 0.0866 and 0.15
    return np.array([
        [0, 0, 0],
        [a, -a, 0],
        [b, b, 0],
        [0, 0, 0],
        [-a, 0, a],
        [b, 0, b],
        [0, 0, 0],
        [0, a, -a],
        [0, b, b],
    ])


EXPERIMENT_RADIUS = 0.110
EXPERIMENT_MASS = 0.600
EXPERIMENT_COORDS = [(0.0, 2.775), (0.0, -1.885), (0.0, 0.8377)]


def experiment_wrench(mass: float = EXPERIMENT_MASS) -> np.ndarray:
    """f_o = (0, 0, -m g, 0, 0, 0), Example 1's sign convention."""
    return np.array([0.0, 0.0, -mass * GRAVITY, 0.0, 0.0, 0.0])


def experiment() -> GraspProblem:
    """Section V.B: 600 g sphere of radius 110 mm, three PCWF contacts, mu = 0.5."""
    return sphere_grasp(EXPERIMENT_RADIUS, EXPERIMENT_COORDS, experiment_wrench(), "experiment")


def paper_set() -> list[GraspProblem]:
    return [example1(), experiment()]
