"""The fuzz through the benchmark's store (bench/fuzz_run.py): its rows journaled in the
FUZZ schema, a run killed midway and started again gives the rows of one uninterrupted
run, and a directory of another configuration is refused."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from gfobench.bench.fuzz_run import FuzzConfig, run_fuzz
from gfobench.bench.store import storage
from gfobench.bench.store.schema import FUZZ
from gfobench.errors import RunDirError

ALGS = ("liu-li", "maxdet-kkt")
GRASPS = 20
#: what depends on the machine's clock, not on the grasp and the algorithm
TIMED = ["wall_s", "solve_s", "online_s", "reference_s", "hang"]


class Stop(Exception):
    """Stands for a kill: the run ends mid-way, without its final writes."""


def _config(out, **kw) -> FuzzConfig:
    # a roomy time limit: the verdicts must not depend on how loaded the machine is
    return FuzzConfig(out, ALGS, **({"count": GRASPS, "time_limit": 10.0} | kw))


def _rows(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=TIMED).reset_index(drop=True)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    return out, run_fuzz(_config(out))


def test_an_uninterrupted_run_stores_every_row_in_the_schema(uninterrupted):
    out, summary = uninterrupted
    assert summary.judged == len(summary.rows) == GRASPS * len(ALGS)
    stored = storage.read_table(out, FUZZ)
    assert set(zip(stored["index"], stored["algorithm"], strict=True)) == {
        (i, a) for i in range(GRASPS) for a in ALGS}
    assert not (out / ".fuzz.journal.jsonl").exists()  # folded into fuzz.parquet
    run = json.loads((out / "run.json").read_text())
    assert run["rows"] == GRASPS * len(ALGS) and run["starts"] == 1
    meta = json.loads((out / "metadata.json").read_text())["runs"]
    assert meta[-1]["key"]["config"]["algorithms"] == list(ALGS)
    assert (out / "table.md").read_text().count("| liu-li |") > 1


def test_a_run_killed_midway_and_resumed_gives_the_same_rows(uninterrupted, tmp_path):
    out = tmp_path / "resumed"
    seen = []

    def stop_at_seven(done: int, todo: int) -> None:
        seen.append(todo)
        if done == 7:
            raise Stop

    with pytest.raises(Stop):
        run_fuzz(_config(out), on_grasp=stop_at_seven)
    assert not (out / "run.json").exists()  # not finished
    partial = storage.read_table(out, FUZZ)
    assert 7 * len(ALGS) <= len(partial) < GRASPS * len(ALGS)
    # as a SIGKILL leaves it: no snapshot since the last flush, a torn last journal line
    (out / "fuzz.parquet").unlink()
    with open(out / ".fuzz.journal.jsonl", "a") as f:
        f.write('{"index": 19, "algor')
    summary = run_fuzz(_config(out))
    assert summary.judged == GRASPS * len(ALGS) - len(partial)  # only what was missing
    pd.testing.assert_frame_equal(_rows(summary.rows), _rows(uninterrupted[1].rows))
    pd.testing.assert_frame_equal(_rows(storage.read_table(out, FUZZ).sort_values(
        ["index", "algorithm"], ignore_index=True)), _rows(storage.read_table(
            uninterrupted[0], FUZZ).sort_values(["index", "algorithm"], ignore_index=True)))
    assert json.loads((out / "run.json").read_text())["starts"] == 2
    assert (out / "table.md").read_text() == (uninterrupted[0] / "table.md").read_text()
    assert seen[0] == GRASPS


def test_a_finished_run_started_again_judges_nothing(uninterrupted):
    out, whole = uninterrupted
    again = run_fuzz(_config(out))
    assert again.judged == 0
    pd.testing.assert_frame_equal(_rows(again.rows), _rows(whole.rows))


def test_another_configuration_in_the_same_directory_is_refused(uninterrupted):
    out, _ = uninterrupted
    before = (out / "fuzz.parquet").read_bytes()
    with pytest.raises(RunDirError, match=r"another run \(.*time_limit 10\.0 -> 0\.5"):
        run_fuzz(_config(out, time_limit=0.5))
    with pytest.raises(RunDirError, match=r"algorithms \['liu-li', 'maxdet-kkt'\] -> "
                                          r"\['liu-li'\]"):
        run_fuzz(FuzzConfig(out, ("liu-li",), count=GRASPS, time_limit=10.0))
    assert (out / "fuzz.parquet").read_bytes() == before


def test_a_directory_of_an_older_fuzz_run_is_refused(tmp_path):
    pd.DataFrame({"index": [0], "algorithm": ["htl"]}).to_parquet(tmp_path / "rows.parquet")
    with pytest.raises(RunDirError, match="without a key"):
        run_fuzz(_config(tmp_path))


def test_runs_made_in_pieces_merge_and_the_report_reads_the_store(uninterrupted, tmp_path):
    """scripts/fuzz_merge.py on two store runs: one fuzz.parquet in the FUZZ schema, the
    rows of the uninterrupted run's grasps; the report's section reads it."""
    import importlib.util
    from pathlib import Path

    from gfobench.report.reliability import reliability_section

    path = Path(__file__).resolve().parents[2] / "scripts" / "fuzz_merge.py"
    spec = importlib.util.spec_from_file_location("fuzz_merge", path)
    assert spec is not None and spec.loader is not None
    merge = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(merge)
    parts = []
    for start in (0, 3):
        parts.append(tmp_path / f"part-{start}")
        run_fuzz(_config(parts[-1], count=3, start=start))
    out = tmp_path / "results" / "fuzz-merged"
    assert merge.main(["--out", str(out), *map(str, parts)]) == 0
    merged = storage.read_table(out, FUZZ)
    whole = uninterrupted[1].rows
    pd.testing.assert_frame_equal(_rows(merged), _rows(whole[whole["index"] < 6]))
    text = reliability_section(tmp_path / "results")
    assert "fuzz-merged: 6 adversarial grasps" in text and "| liu-li |" in text


def test_a_check_not_made_is_stored_as_none_and_a_wrong_value_refused(uninterrupted, tmp_path):
    from gfobench.errors import SchemaError

    row = storage.read_table(uninterrupted[0], FUZZ).iloc[0].to_dict()
    rows = [row | {"index": 100, "gap_ok": None}, row | {"index": 101, "gap_ok": True}]
    with storage.Table(tmp_path, FUZZ) as table:
        table.add(rows)
    journal = storage.Table(tmp_path, FUZZ, create=False)  # parquet and journal, read back
    assert [r["gap_ok"] for r in journal.rows()] == [None, True]
    (tmp_path / ".fuzz.journal.jsonl").unlink()  # the parquet file alone
    assert list(storage.read_table(tmp_path, FUZZ)["gap_ok"]) == [None, True]
    with pytest.raises(SchemaError, match="gap_ok='yes' is not a bool or None"):
        storage.Table(tmp_path, FUZZ).add([row | {"gap_ok": "yes"}])
