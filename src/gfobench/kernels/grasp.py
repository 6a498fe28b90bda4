"""The grasp data of a control step from raw arrays, compiled: contact frames and the grasp
map G (conventions.md section 1), with the validation a control loop needs, without a
Python object per contact.

Model codes: 0 FPC (x_n), 1 PCWF (x_t1, x_t2, x_n), 2 SFCE (x_t1, x_t2, x_n, x_tau).
The frames follow ``gfobench.problems.contact.contact_frames`` exactly (t1 from the given
tangent, else from the coordinate axis least aligned with n), so G equals
``GraspProblem.G`` for the same contacts.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: error codes of ``grasp_map`` (the Python layer turns them into InvalidProblem)
OK, BAD_POSITION, BAD_NORMAL, BAD_TANGENT = 0, 1, 2, 3
LIMIT = 1e9  # as gfobench.problems.contact.LIMIT


@njit(cache=True)
def unit_normal(v: np.ndarray, out: np.ndarray) -> bool:
    """out = v / |v| (as contact._unit: scaled first, unit vectors kept as they are)."""
    scale = max(abs(v[0]), abs(v[1]), abs(v[2]))
    if not (scale > 0.0 and scale < np.inf):
        return False
    if scale <= 1.0 and abs(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] - 1.0) <= 4.5e-16:
        out[0], out[1], out[2] = v[0], v[1], v[2]
        return True
    u0, u1, u2 = v[0] / scale, v[1] / scale, v[2] / scale
    r = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    if scale * r < 1e-12:
        return False
    out[0], out[1], out[2] = u0 / r, u1 / r, u2 / r
    return True


@njit(cache=True)
def frame(n: np.ndarray, t: np.ndarray, R: np.ndarray) -> bool:
    """R = [t1, t2, n] (columns) from a unit n and a tangent t (NaN: none given)."""
    if math.isnan(t[0]):
        a0, a1, a2 = abs(n[0]), abs(n[1]), abs(n[2])
        j = 0 if a0 <= a1 and a0 <= a2 else (1 if a1 <= a2 else 2)
        t0 = 1.0 if j == 0 else 0.0
        t1 = 1.0 if j == 1 else 0.0
        t2 = 1.0 if j == 2 else 0.0
    else:
        if not (math.isfinite(t[0]) and math.isfinite(t[1]) and math.isfinite(t[2])):
            return False
        t0, t1, t2 = t[0], t[1], t[2]
        # normalized first, as contact._unit does, so the test below is contact._validated's
        scale = max(abs(t0), abs(t1), abs(t2))
        if not scale > 0.0:
            return False
        if not (scale <= 1.0 and abs(t0 * t0 + t1 * t1 + t2 * t2 - 1.0) <= 4.5e-16):
            t0, t1, t2 = t0 / scale, t1 / scale, t2 / scale
            u = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
            if scale * u < 1e-12:
                return False
            t0, t1, t2 = t0 / u, t1 / u, t2 / u
    d = t0 * n[0] + t1 * n[1] + t2 * n[2]
    t0, t1, t2 = t0 - d * n[0], t1 - d * n[1], t2 - d * n[2]
    r = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    if not r > 1e-9:
        return False
    t0, t1, t2 = t0 / r, t1 / r, t2 / r
    R[0, 0], R[1, 0], R[2, 0] = t0, t1, t2
    R[0, 1] = n[1] * t2 - n[2] * t1
    R[1, 1] = n[2] * t0 - n[0] * t2
    R[2, 1] = n[0] * t1 - n[1] * t0
    R[0, 2], R[1, 2], R[2, 2] = n[0], n[1], n[2]
    return True


@njit(cache=True)
def _column(G: np.ndarray, col: int, p: np.ndarray, R: np.ndarray, j: int) -> None:
    """G[:, col] = [R e_j; p x R e_j] (a force along the frame's axis j at p)."""
    f0, f1, f2 = R[0, j], R[1, j], R[2, j]
    G[0, col], G[1, col], G[2, col] = f0, f1, f2
    G[3, col] = p[1] * f2 - p[2] * f1
    G[4, col] = p[2] * f0 - p[0] * f2
    G[5, col] = p[0] * f1 - p[1] * f0


@njit(cache=True)
def grasp_map(positions: np.ndarray, normals: np.ndarray, tangents: np.ndarray,
              model: np.ndarray, off: np.ndarray, G: np.ndarray, frames: np.ndarray,
              bad: np.ndarray) -> int:
    """Frames (k, 3, 3) and G (6 x n, zeroed here) of k contacts; returns OK or an error
    code with the contact's index in ``bad[0]``."""
    k = model.shape[0]
    n_hat = np.empty(3)
    G[:, :] = 0.0
    for i in range(k):
        p = positions[i]
        for a in range(3):
            if not (abs(p[a]) <= LIMIT):
                bad[0] = i
                return BAD_POSITION
        if not unit_normal(normals[i], n_hat):
            bad[0] = i
            return BAD_NORMAL
        if not frame(n_hat, tangents[i], frames[i]):
            bad[0] = i
            return BAD_TANGENT
        o = off[i]
        R = frames[i]
        if model[i] == 0:
            _column(G, o, p, R, 2)
        else:
            _column(G, o, p, R, 0)
            _column(G, o + 1, p, R, 1)
            _column(G, o + 2, p, R, 2)
            if model[i] == 2:  # the torsion x_tau about n: [0; n]
                G[3, o + 3], G[4, o + 3], G[5, o + 3] = R[0, 2], R[1, 2], R[2, 2]
    return OK


@njit(cache=True)
def world_forces(x: np.ndarray, model: np.ndarray, off: np.ndarray, frames: np.ndarray,
                 out: np.ndarray) -> None:
    """Per contact [fx, fy, fz, torsion] in the object frame, (k, 4)."""
    for i in range(model.shape[0]):
        o, R = off[i], frames[i]
        if model[i] == 0:
            l0, l1, l2 = 0.0, 0.0, x[o]
        else:
            l0, l1, l2 = x[o], x[o + 1], x[o + 2]
        for a in range(3):
            out[i, a] = R[a, 0] * l0 + R[a, 1] * l1 + R[a, 2] * l2
        out[i, 3] = x[o + 3] if model[i] == 2 else 0.0
