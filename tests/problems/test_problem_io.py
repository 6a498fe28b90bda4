"""Problem files: round trips, and every malformed file or contact is an InvalidProblem.

Property tests (hypothesis) put arbitrary JSON values into every field, drop fields, and
build each documented kind of bad input; the only exception allowed is InvalidProblem,
with a one-line message naming the contact and the field.
"""

from __future__ import annotations

import json
import math
import string

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gfobench.errors import InvalidProblem
from gfobench.problems.generators import generate
from gfobench.problems.io import load_problem, load_problems, save_problem, save_problems
from gfobench.problems.paper import example1
from gfobench.problems.problem import GraspProblem

SETTINGS = settings(max_examples=150, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])
CONTACT_FIELDS = ("position", "normal", "tangent", "model", "mu", "mu_torsion")
TOP_FIELDS = ("name", "contacts", "wrench", "e0")


def valid_dict() -> dict:
    """Three contacts, one of each model, n = 8."""
    return {
        "name": "box3",
        "contacts": [
            {"position": [0.05, 0.0, 0.0], "normal": [-1.0, 0.0, 0.0], "model": "PCWF",
             "mu": 0.5, "tangent": [0.0, 0.0, 1.0]},
            {"position": [-0.05, 0.0, 0.0], "normal": [1.0, 0.0, 0.0], "model": "SFCE",
             "mu": 0.6, "mu_torsion": 0.01},
            {"position": [0.0, 0.0, -0.05], "normal": [0.0, 0.0, 1.0], "model": "FPC"},
        ],
        "wrench": [0.0, 0.0, -5.0, 0.0, 0.0, 0.0],
    }


def write(tmp_path, data, name="p.json"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def assert_one_line(exc: InvalidProblem) -> str:
    msg = str(exc)
    assert msg and "\n" not in msg
    return msg


def close(a, b, rtol=1e-15):
    """JSON structures equal, numbers to rtol."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(close(a[k], b[k])
                                                                     for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(close, a, b))
    if isinstance(a, float) or isinstance(b, float):
        return math.isclose(a, b, rel_tol=rtol, abs_tol=1e-300)
    return a == b


# -- round trips -----------------------------------------------------------------------
def test_round_trip_file_problem_file(tmp_path):
    problems = (generate("paper") + generate("random", 5, seed=1)
                + generate("singular", 2, seed=1) + generate("infeasible", 4, seed=1))
    first = tmp_path / "a.json"
    save_problems(problems, first)
    loaded = load_problems(first)
    second = tmp_path / "b.json"
    save_problems(loaded, second)
    assert close(json.loads(first.read_text()), json.loads(second.read_text()))
    assert second.read_text() == (save_problems(load_problems(second), tmp_path / "c.json")
                                  or (tmp_path / "c.json").read_text())
    for p, q in zip(problems, loaded, strict=True):
        assert p.name == q.name and p.models == q.models
        np.testing.assert_allclose(q.G, p.G, atol=1e-15)
        np.testing.assert_array_equal(q.wrench, p.wrench)


def test_single_problem_file_and_example1_written_by_hand(tmp_path):
    r, s = 0.1, np.sqrt(3) / 2
    data = {"name": "example1", "contacts": [
        {"position": [-r / 2, -r * s, 0], "normal": [0.5, s, 0], "tangent": [0, 0, 1],
         "model": "PCWF", "mu": 0.5},
        {"position": [r, 0, 0], "normal": [-2, 0, 0], "tangent": [0, 0, 1],  # not unit
         "model": "PCWF", "mu": 0.5},
        {"position": [-r / 2, r * s, 0], "normal": [0.5, -s, 0], "tangent": [0, 0, 1],
         "model": "PCWF", "mu": 0.5}],
        "wrench": [0, 0, -10, 0, 0, 0]}
    p = load_problem(write(tmp_path, data))
    np.testing.assert_allclose(p.G, example1().G, atol=1e-15)
    np.testing.assert_allclose(p.contacts[1].normal, [-1, 0, 0])
    save_problem(p, tmp_path / "out.json")
    assert isinstance(json.loads((tmp_path / "out.json").read_text()), dict)
    assert load_problems(tmp_path / "out.json")[0].name == "example1"


def test_problem_set_files(tmp_path):
    path = tmp_path / "set.json"
    save_problems(generate("random", 3, seed=2), path)
    assert [p.name for p in load_problems(path)] == [p.name for p in generate("random", 3,
                                                                              seed=2)]
    with pytest.raises(InvalidProblem, match="3 problems"):
        load_problem(path)
    with pytest.raises(InvalidProblem, match="empty"):
        load_problems(write(tmp_path, []))


def test_defaults_e0_and_the_weights(tmp_path):
    d = valid_dict()
    p = load_problem(write(tmp_path, d))
    np.testing.assert_array_equal(p.weights, [0, 0, 1, 0, 0, 1, 0, 1])
    d["e0"] = [1.0] * 8
    q = load_problem(write(tmp_path, d))
    np.testing.assert_array_equal(q.weights, np.ones(8))
    assert q.to_dict()["e0"] == [1.0] * 8


# -- malformed input: always InvalidProblem, naming the contact and the field -----------
json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.integers(min_value=10**300)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=5), inner,
                                                                max_size=4),
    max_leaves=12,
)


def build(data) -> GraspProblem | None:
    """from_dict, allowing only InvalidProblem (with a one-line message)."""
    try:
        return GraspProblem.from_dict(data)
    except InvalidProblem as exc:
        assert_one_line(exc)
        return None


@SETTINGS
@given(field=st.sampled_from(CONTACT_FIELDS), index=st.integers(0, 2), value=json_values)
def test_garbage_in_any_contact_field_is_invalid_problem_or_valid(field, index, value):
    d = valid_dict()
    d["contacts"][index][field] = value
    try:
        p = GraspProblem.from_dict(d)
    except InvalidProblem as exc:
        msg = assert_one_line(exc)
        assert f"contact {index}" in msg
        return
    # accepted: then every number in it is finite and the normal unit length
    c = p.contacts[index]
    assert np.all(np.isfinite(c.position)) and abs(np.linalg.norm(c.normal) - 1) < 1e-12


@SETTINGS
@given(field=st.sampled_from(TOP_FIELDS), value=json_values)
def test_garbage_in_any_top_level_field_is_invalid_problem_or_valid(field, value):
    d = valid_dict()
    d[field] = value
    p = build(d)
    if p is not None:
        assert p.wrench.shape == (6,) and np.all(np.isfinite(p.wrench))


@SETTINGS
@given(value=json_values)
def test_garbage_as_a_whole_problem_or_contact_is_invalid_problem(value):
    build(value)
    d = valid_dict()
    d["contacts"][1] = value
    build(d)
    d = valid_dict()
    d["contacts"] = value
    build(d)


@SETTINGS
@given(value=json_values)
def test_garbage_files_are_invalid_problem(tmp_path, value):
    path = write(tmp_path, json.dumps(value))
    try:
        load_problems(path)
    except InvalidProblem as exc:
        assert_one_line(exc)


@SETTINGS
@given(text=st.text(alphabet=string.printable + "\u00e9\u2603", max_size=30))
def test_invalid_json_text_is_invalid_problem(tmp_path, text):
    try:
        json.loads(text)
    except ValueError:
        with pytest.raises(InvalidProblem, match="not valid JSON") as info:
            load_problems(write(tmp_path, text))
        assert_one_line(info.value)


def test_unreadable_and_non_utf8_files(tmp_path):
    with pytest.raises(InvalidProblem, match="cannot read"):
        load_problems(tmp_path / "missing.json")
    with pytest.raises(InvalidProblem, match="cannot read"):
        load_problems(tmp_path)
    bad = tmp_path / "bin.json"
    bad.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(InvalidProblem, match="not valid JSON"):
        load_problems(bad)
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100000 + "]" * 100000)
    with pytest.raises(InvalidProblem):
        load_problems(deep)


@SETTINGS
@given(field=st.sampled_from(CONTACT_FIELDS), index=st.integers(0, 2),
       bad=st.sampled_from([math.nan, math.inf, -math.inf]), slot=st.integers(0, 2))
def test_non_finite_numbers_name_contact_and_field(field, index, bad, slot):
    d = valid_dict()
    c = d["contacts"][index]
    if field == "model":
        return
    if field in ("mu", "mu_torsion"):
        if c["model"] == "FPC" or (field == "mu_torsion" and c["model"] != "SFCE"):
            return  # ignored for this model
        c[field] = bad
    else:
        vec = list(c.get(field, [0.0, 1.0, 0.0]))
        vec[slot] = bad
        c[field] = vec
    with pytest.raises(InvalidProblem) as info:
        GraspProblem.from_dict(d)
    msg = assert_one_line(info.value)
    assert f"contact {index}" in msg and field in msg


@SETTINGS
@given(bad=st.sampled_from([math.nan, math.inf, -math.inf]), slot=st.integers(0, 5),
       field=st.sampled_from(["wrench", "e0"]))
def test_non_finite_wrench_or_weights(bad, slot, field):
    d = valid_dict()
    d[field] = [1.0] * (6 if field == "wrench" else 8)
    d[field][slot] = bad
    with pytest.raises(InvalidProblem, match=field):
        GraspProblem.from_dict(d)


@SETTINGS
@given(index=st.integers(0, 2), scale=st.floats(0, 1e-13))
def test_zero_normal(index, scale):
    d = valid_dict()
    d["contacts"][index]["normal"] = [scale, -scale, 0.0]
    with pytest.raises(InvalidProblem, match=f"contact {index}: normal is zero"):
        GraspProblem.from_dict(d)


@SETTINGS
@given(index=st.integers(0, 2), c=st.floats(-1e6, 1e6).filter(lambda v: v != 0),
       zero=st.booleans())
def test_tangent_parallel_to_normal_or_zero(index, c, zero):
    d = valid_dict()
    n = d["contacts"][index]["normal"]
    d["contacts"][index]["tangent"] = [0.0, 0.0, 0.0] if zero else [c * v for v in n]
    with pytest.raises(InvalidProblem, match=f"contact {index}: tangent"):
        GraspProblem.from_dict(d)


@SETTINGS
@given(index=st.integers(0, 1), mu=st.floats(max_value=0.0) | st.integers(max_value=0),
       field=st.sampled_from(["mu", "mu_torsion"]))
def test_mu_not_positive(index, mu, field):
    d = valid_dict()  # contact 0 PCWF, contact 1 SFCE
    if field == "mu_torsion" and index == 0:
        index = 1
    d["contacts"][index][field] = mu
    with pytest.raises(InvalidProblem, match=f"contact {index}: {field}"):
        GraspProblem.from_dict(d)


def test_missing_fields_are_named():
    for field, pattern in [("mu_torsion", "contact 1: mu_torsion is missing"),
                           ("mu", "contact 0: mu is missing"),
                           ("position", "contact 0: position is missing"),
                           ("normal", "contact 0: normal is missing")]:
        d = valid_dict()
        d["contacts"][0 if field != "mu_torsion" else 1].pop(field)
        with pytest.raises(InvalidProblem, match=pattern):
            GraspProblem.from_dict(d)
    for field in ("contacts", "wrench"):
        d = valid_dict()
        d.pop(field)
        with pytest.raises(InvalidProblem, match=field):
            GraspProblem.from_dict(d)
    d = valid_dict()
    d["contacts"] = []
    with pytest.raises(InvalidProblem, match="contacts"):
        GraspProblem.from_dict(d)
    d = valid_dict()
    d["contacts"][2]["mu"] = None  # ignored for FPC: still valid
    assert GraspProblem.from_dict(d).contacts[2].mu == 0.0


@SETTINGS
@given(index=st.integers(0, 2), model=st.text(max_size=6))
def test_unknown_model(index, model):
    if model.upper() in ("FPC", "PCWF", "SFCE"):
        return
    d = valid_dict()
    d["contacts"][index]["model"] = model
    with pytest.raises(InvalidProblem, match=f"contact {index}: model"):
        GraspProblem.from_dict(d)


@SETTINGS
@given(length=st.integers(0, 12), field=st.sampled_from(["wrench", "e0"]))
def test_wrench_not_six_numbers_and_e0_of_the_wrong_length(length, field):
    right = 6 if field == "wrench" else 8
    if length == right:
        return
    d = valid_dict()
    d[field] = [1.0] * length
    with pytest.raises(InvalidProblem, match=field):
        GraspProblem.from_dict(d)


def test_strings_and_booleans_are_not_numbers():
    for field, value in [("position", ["1", "2", "3"]), ("normal", [True, 0, 0]),
                         ("mu", "0.5"), ("mu", True)]:
        d = valid_dict()
        d["contacts"][0][field] = value
        with pytest.raises(InvalidProblem, match=f"contact 0: {field}"):
            GraspProblem.from_dict(d)
    d = valid_dict()
    d["wrench"] = ["0"] * 6
    with pytest.raises(InvalidProblem, match="wrench"):
        GraspProblem.from_dict(d)


def test_a_bad_problem_in_a_set_is_named(tmp_path):
    good, bad = valid_dict(), valid_dict()
    bad["name"] = "broken"
    bad["contacts"][2]["normal"] = [0, 0, 0]
    with pytest.raises(InvalidProblem) as info:
        load_problems(write(tmp_path, [good, bad]))
    msg = assert_one_line(info.value)
    assert "problem 1 (broken): contact 2: normal is zero" in msg
    assert str(tmp_path) in msg


def test_subnormal_scale_numbers_are_read_as_zero():
    from gfobench.problems.problem import GraspProblem

    p = GraspProblem.from_dict({"contacts": [{"position": [0.1, 1e-210, 0], "normal": [0, 0, 1],
                                              "mu": 0.5}], "wrench": [0, 0, 1e-300, 0, 0, 1.0]})
    assert p.contacts[0].position[1] == 0.0 and p.wrench[2] == 0.0 and p.wrench[5] == 1.0
