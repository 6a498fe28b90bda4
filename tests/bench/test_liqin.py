"""The Li-Qin table's measurement: every (model, fingers) row, ``repeat`` interleaved
samples per median, the solves it times ending optimal."""

from __future__ import annotations

import json

import numpy as np

from gfobench.bench import liqin


def test_liqin_measures_every_row_with_the_repeat_asked(tmp_path):
    liqin.collect(tmp_path, rerun=False, algs=["bhm", "bhm-liqin"], repeat=2)
    data = json.loads((tmp_path / liqin.LIQIN).read_text())
    assert data["repeat"] == 2
    rows = data["rows"]
    assert [(r["model"], r["fingers"]) for r in rows[1:]] == [
        (m, k) for m in liqin.MODELS for k in liqin.FINGERS]
    assert rows[0]["ref39"] == liqin.REF39
    for r in rows:
        assert all(len(v) == 2 for v in r["samples"].values()), r
        assert r["solve_full_s"] == np.median(r["samples"]["solve_full_s"])
        assert r["solve_status"] == "optimal", r


def test_liqin_is_not_measured_without_both_bhm_variants(tmp_path):
    liqin.collect(tmp_path, rerun=False, algs=["bhm"], repeat=2)
    assert not (tmp_path / liqin.LIQIN).exists()
