"""One grasp drawn for a person to check by eye (``gfobench solve --plot``): the contact
points, the friction cones to scale and the computed forces in 3D, and the solve's
convergence (phi and lambda_min(Q) per iteration) beside it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from gfobench.algorithms.base import SolveResult
from gfobench.problems.contact import ContactModel
from gfobench.problems.problem import GraspProblem
from gfobench.report.plots import _save, _styled


def _cone_mesh(p: np.ndarray, R: np.ndarray, mu: float, height: float):
    """A friction cone of half-angle atan(mu) at p, opening along the inward normal."""
    th = np.linspace(0, 2 * np.pi, 25)
    h = np.linspace(0, height, 2)
    T, Hh = np.meshgrid(th, h)
    r = mu * Hh
    local = np.stack((r * np.cos(T), r * np.sin(T), Hh))  # (3, 2, 25) in [t1, t2, n]
    world = np.einsum("ij,jab->iab", R, local) + p[:, None, None]
    return world[0], world[1], world[2]


@_styled
def grasp_figure(problem: GraspProblem, result: SolveResult, path: Path) -> bool:
    """Draw ``problem`` with ``result``'s forces (if any) and its convergence; PNG."""
    fig = Figure(figsize=(10.5, 4.6))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    P, frames = problem.positions, problem.frames
    size = max(float(np.max(np.linalg.norm(P, axis=1))), 1e-3)
    forces = problem.forces_world(result.x) if result.x is not None else None
    fmax = max(float(np.max(np.linalg.norm(forces[:, :3], axis=1))), 1e-12) \
        if forces is not None else 1.0
    ax.scatter(*P.T, color="k", s=18, depthshade=False, label="contacts")
    ax.scatter([0], [0], [0], color="C3", marker="x", s=40, label="object frame O")
    for i, c in enumerate(problem.contacts):
        R = frames[i]
        if c.model is not ContactModel.FPC:
            X, Y, Z = _cone_mesh(P[i], R, c.mu, 0.5 * size)
            ax.plot_surface(X, Y, Z, color="C0", alpha=0.18, linewidth=0)
        n = R[:, 2]
        ax.plot(*np.stack((P[i], P[i] + 0.5 * size * n)).T, color="C0", lw=0.8)
        if forces is not None:
            f = forces[i, :3] / fmax * 0.8 * size
            ax.quiver(*P[i], *f, color="C1", lw=1.6, arrow_length_ratio=0.15)
        ax.text(*P[i], f" {i}", fontsize=8)
    w = problem.wrench[:3]
    if np.linalg.norm(w) > 0:
        wv = w / np.linalg.norm(w) * 0.8 * size
        ax.quiver(0, 0, 0, *wv, color="C3", lw=1.2, arrow_length_ratio=0.15)
    lim = 1.3 * size
    ax.set(xlim=(-lim, lim), ylim=(-lim, lim), zlim=(-lim, lim), xlabel="x [m]",
           ylabel="y [m]", zlabel="z [m]")
    ax.set_box_aspect((1, 1, 1))
    title = f"{problem.name[:60]}: {result.algorithm}, {result.status}"
    ax.set_title(title + "\nblue: friction cones on the inward normals; red: f_o (force)"
                 + ("" if forces is None else
                    f"\norange: contact forces to scale, largest {fmax:.3g} N"), fontsize=8)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, 1.0))

    hist = result.history
    a1 = fig.add_subplot(2, 2, 2)
    a2 = fig.add_subplot(2, 2, 4, sharex=a1)
    if hist:
        k = np.arange(len(hist))
        phi = np.array([h.objective for h in hist])
        lam = np.array([h.min_eig for h in hist])
        finite = np.isfinite(phi)
        a1.plot(k[finite], phi[finite], marker="o", ms=3)
        a2.plot(k, lam, marker="o", ms=3, color="C2")
        a2.axhline(0.0, color="k", lw=0.6, ls=":")
    else:
        a1.text(0.5, 0.5, "no per-iteration history", ha="center", va="center",
                transform=a1.transAxes)
    a1.set_ylabel("phi(x_k)")
    a1.set_title(f"convergence ({result.iterations} iterations)", fontsize=8)
    a2.set(xlabel="iteration", ylabel="lambda_min(Q(x_k))")
    if hist and math.isfinite(result.objective):
        a1.axhline(result.objective, color="k", lw=0.6, ls=":")
    return _save(fig, path)
