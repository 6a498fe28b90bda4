"""Run directories: a refusal names only what differs, comes before anything is written,
paths are resolved; provenance is gfobench's own commit; journals folded at the end."""

from __future__ import annotations

import json
import subprocess

from gfobench.bench.store import storage
from gfobench.bench.store.metadata import _git_commit
from gfobench.bench.store.rundir import differences
from gfobench.bench.store.schema import GRADIENT_PATH
from gfobench.bench.store.storage import fold_journals
from gfobench.commands.cli import main


def test_differences_name_only_what_changed_lists_and_tuples_alike():
    old = {"settings": ["low", "mid", "high"], "fingers": [2, 3], "seed": 0}
    new = {"settings": ("mid",), "fingers": (2, 3), "seed": 0}
    assert differences(old, new) == "settings ['low', 'mid', 'high'] -> ['mid']"


def test_another_runs_directory_is_refused_before_anything_is_written(tmp_path, capsys):
    out = tmp_path / "runs" / "mine"
    out.mkdir(parents=True)
    (out / "results.parquet").write_bytes(b"")
    key = {"config": {"seed": 7}, "gfobench": "0", "git_commit": None}
    (out / "metadata.json").write_text(json.dumps({"runs": [{"key": key}]}))
    before = sorted(p.name for p in out.iterdir())
    code = main(["run", "--sets", "paper", "--algorithms", "liu-li", "--quick",
                 "--no-progress", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "holds results of another run" in err and "writing" not in err
    assert sorted(p.name for p in out.iterdir()) == before  # not even a lock file


def test_problem_paths_are_resolved_in_the_run_key(tmp_path, monkeypatch):
    from gfobench.commands.cli import build_parser
    from gfobench.commands.run_cmd import config_from_args

    (tmp_path / "mydir").mkdir()
    monkeypatch.chdir(tmp_path)
    a = config_from_args(build_parser().parse_args(["run", "--problems", "mydir"]))
    b = config_from_args(build_parser().parse_args(["run", "--problems",
                                                    f"{tmp_path}/mydir/"]))
    assert a.problems == b.problems == (str(tmp_path / "mydir"),)


def _git(where, *cmd):
    subprocess.run(["git", "-c", "user.email=a@b", "-c", "user.name=a", *cmd], cwd=where,
                   check=True, capture_output=True)


def test_the_commit_is_gfobenchs_own_never_a_surrounding_repository(tmp_path):
    pkg = tmp_path / "venv" / "site-packages" / "gfobench"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (tmp_path / "mine.txt").write_text("the user's own project")
    _git(tmp_path, "init", "-q")
    _git(tmp_path, "add", "mine.txt")
    _git(tmp_path, "commit", "-qm", "user")
    assert _git_commit(pkg) is None  # an installed copy inside the user's repository
    _git(tmp_path, "add", "venv")
    _git(tmp_path, "commit", "-qm", "pkg")
    assert _git_commit(pkg) is not None  # a source checkout that tracks the package
    assert _git_commit() is None or len(_git_commit().split("-")[0]) == 40


def test_a_finished_run_folds_its_journals_into_parquet(tmp_path):
    with storage.Table(tmp_path, GRADIENT_PATH, flush_every=1e9) as t:
        t.add([{"problem": "p", "step": i, "y": [0.0, 1.0], "lambda_min": -1.0 + i}
               for i in range(5)])
    journal = tmp_path / ".gradient_path.journal.jsonl"
    assert journal.exists()
    fold_journals(tmp_path)
    assert not journal.exists()
    assert len(storage.read_table(tmp_path, GRADIENT_PATH)) == 5


def test_the_command_line_names_the_directory_written():
    from gfobench.commands.cli import build_parser
    from gfobench.commands.run_cmd import command_line, config_from_args

    args = build_parser().parse_args(["run", "--quick"])
    cfg = config_from_args(args)
    line = command_line(args, cfg.out)
    assert line[line.index("--out") + 1] == cfg.out and "<date-time>" not in " ".join(line)
