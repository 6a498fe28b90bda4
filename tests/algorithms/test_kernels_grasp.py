"""The compiled grasp data against the numpy grasp model: the same frames and G."""

from __future__ import annotations

import numpy as np
import pytest

from gfobench.kernels import grasp as kg
from gfobench.problems.generators import generate
from gfobench.problems.paper import example1, experiment

CODES = {"FPC": 0, "PCWF": 1, "SFCE": 2}


def _arrays(p):
    k = p.k
    pos = np.stack([c.position for c in p.contacts])
    nor = np.stack([c.normal for c in p.contacts])
    tan = np.stack([np.full(3, np.nan) if c.tangent is None else c.tangent
                    for c in p.contacts])
    model = np.array([CODES[m.value] for m in p.models], dtype=np.int64)
    off = np.array(p.lmi.offsets, dtype=np.int64)
    return pos, nor, tan, model, off, k


def _compiled(p, scale_normals=1.0):
    pos, nor, tan, model, off, k = _arrays(p)
    G = np.full((6, p.n), np.nan)
    frames = np.empty((k, 3, 3))
    bad = np.zeros(1, dtype=np.int64)
    code = kg.grasp_map(pos, scale_normals * nor, tan, model, off, G, frames, bad)
    return code, G, frames


@pytest.mark.parametrize("p", [example1(), experiment(), *generate("random", 25, 7),
                               *generate("singular", 8, 7), *generate("trajectory", 5, 0)],
                         ids=lambda p: p.name)
def test_compiled_grasp_map_equals_the_numpy_one(p):
    code, G, frames = _compiled(p)
    assert code == kg.OK
    np.testing.assert_allclose(frames, p.frames, rtol=0, atol=1e-15)
    np.testing.assert_allclose(G, p.G, rtol=0, atol=1e-14 * max(1.0, np.abs(p.G).max()))
    x = np.random.default_rng(0).normal(size=p.n)
    out = np.empty((p.k, 4))
    pos, nor, tan, model, off, _ = _arrays(p)
    kg.world_forces(x, model, off, frames, out)
    np.testing.assert_allclose(out, p.forces_world(x), atol=1e-14)


def test_unnormalized_normals_give_the_same_grasp_map():
    p = experiment()
    code, G, _ = _compiled(p, scale_normals=3.7)
    assert code == kg.OK
    np.testing.assert_allclose(G, p.G, atol=1e-14)


@pytest.mark.parametrize("field, value, code", [
    ("position", np.nan, kg.BAD_POSITION), ("position", 1e10, kg.BAD_POSITION),
    ("normal", 0.0, kg.BAD_NORMAL), ("normal", np.inf, kg.BAD_NORMAL),
])
def test_bad_arrays_name_the_contact(field, value, code):
    pos, nor, tan, model, off, k = _arrays(experiment())
    target = pos if field == "position" else nor
    target[2] = value
    G, frames, bad = np.empty((6, 9)), np.empty((k, 3, 3)), np.zeros(1, dtype=np.int64)
    assert kg.grasp_map(pos, nor, tan, model, off, G, frames, bad) == code
    assert bad[0] == 2


def test_a_tangent_parallel_to_the_normal_is_refused():
    pos, nor, tan, model, off, k = _arrays(experiment())
    tan[1] = nor[1]
    G, frames, bad = np.empty((6, 9)), np.empty((k, 3, 3)), np.zeros(1, dtype=np.int64)
    assert kg.grasp_map(pos, nor, tan, model, off, G, frames, bad) == kg.BAD_TANGENT
    assert bad[0] == 1
