"""Object surfaces for placing contacts: points with inward normals (and the paper's frame)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SurfacePoint:
    position: np.ndarray
    normal: np.ndarray  # inward unit normal
    tangent: np.ndarray | None = None


@dataclass(frozen=True)
class Sphere:
    """psi(u, v) = (R cos u cos v, -R cos u sin v, R sin u) (Example 1)."""

    radius: float

    def point(self, u: float, v: float) -> SurfacePoint:
        """The paper's frame: t1 = psi_u/|psi_u|, t2 = -psi_v/|psi_v|, n = t1 x t2 (inward)."""
        R = self.radius
        p = np.array([R * np.cos(u) * np.cos(v), -R * np.cos(u) * np.sin(v), R * np.sin(u)])
        t1 = np.array([-np.sin(u) * np.cos(v), np.sin(u) * np.sin(v), np.cos(u)])
        t2 = np.array([np.sin(v), np.cos(v), 0.0])  # -psi_v / |psi_v|
        return SurfacePoint(p, np.cross(t1, t2), t1)

    def sample(self, rng: np.random.Generator) -> SurfacePoint:
        z = rng.uniform(-1.0, 1.0)
        return self.point(float(np.arcsin(z)), float(rng.uniform(-np.pi, np.pi)))


@dataclass(frozen=True)
class Ellipsoid:
    """x^2/a^2 + y^2/b^2 + z^2/c^2 = 1."""

    axes: tuple[float, float, float]

    def sample(self, rng: np.random.Generator) -> SurfacePoint:
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        a = np.asarray(self.axes)
        p = a * d
        outward = p / a**2
        return SurfacePoint(p, -outward / np.linalg.norm(outward))


@dataclass(frozen=True)
class Box:
    """An axis-aligned box of half extents ``half``; contacts stay off the edges."""

    half: tuple[float, float, float]

    def sample(self, rng: np.random.Generator) -> SurfacePoint:
        h = np.asarray(self.half)
        area = np.array([h[1] * h[2], h[0] * h[2], h[0] * h[1]])
        axis = int(rng.choice(3, p=area / area.sum()))
        sign = rng.choice([-1.0, 1.0])
        p = rng.uniform(-0.8, 0.8, size=3) * h
        p[axis] = sign * h[axis]
        n = np.zeros(3)
        n[axis] = -sign
        return SurfacePoint(p, n)


@dataclass(frozen=True)
class Cylinder:
    """A cylinder of radius r and half height h about z, with its two caps."""

    radius: float
    half_height: float

    def sample(self, rng: np.random.Generator) -> SurfacePoint:
        r, h = self.radius, self.half_height
        side, cap = 2 * np.pi * r * 2 * h, 2 * np.pi * r * r
        if rng.uniform() < side / (side + cap):
            th = rng.uniform(-np.pi, np.pi)
            p = np.array([r * np.cos(th), r * np.sin(th), rng.uniform(-0.9, 0.9) * h])
            n = -np.array([np.cos(th), np.sin(th), 0.0])
        else:
            rho, th = 0.8 * r * np.sqrt(rng.uniform()), rng.uniform(-np.pi, np.pi)
            sign = rng.choice([-1.0, 1.0])
            p = np.array([rho * np.cos(th), rho * np.sin(th), sign * h])
            n = np.array([0.0, 0.0, -sign])
        return SurfacePoint(p, n)
