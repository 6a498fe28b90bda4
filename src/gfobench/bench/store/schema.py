"""The tidy tables of a run, declared once: column names and dtypes, checked on every write.

``RESULTS`` has one row per solve (problem, algorithm, settings, repetition); ``TRAJECTORY``
one row per control step of the trajectory experiment; ``CONVERGENCE`` and ``GRADIENT_PATH``
hold the per-iteration data behind the convergence plots; ``FUZZ`` one row per judged solve
of the reliability fuzz (bench/fuzz_run.py; the verdicts: reliability/judge.py).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import pyarrow as pa

from gfobench.errors import SchemaError

_KINDS = {"string": str, "int64": int, "float64": float, "bool": bool, "list": list}
_ARROW = {"string": pa.string(), "int64": pa.int64(), "float64": pa.float64(),
          "bool": pa.bool_(), "maybe_bool": pa.bool_(), "list": pa.list_(pa.float64())}


@dataclass(frozen=True)
class Schema:
    """Ordered column names and dtypes (``string``, ``int64``, ``float64``, ``bool``,
    ``maybe_bool`` = a bool or None: not checked, ``list`` = list of float64), and the
    columns that identify a row."""

    name: str
    columns: tuple[tuple[str, str], ...]
    key: tuple[str, ...]
    #: columns added after the first stored runs: older files without them read as this
    defaults: Mapping[str, object] = field(default_factory=dict)

    _names: tuple[str, ...] = field(init=False, repr=False, compare=False)
    _name_set: frozenset[str] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_names", tuple(c for c, _ in self.columns))
        object.__setattr__(self, "_name_set", frozenset(self._names))

    @property
    def names(self) -> list[str]:
        return list(self._names)

    @property
    def arrow(self) -> pa.Schema:
        return pa.schema([(c, _ARROW[t]) for c, t in self.columns])

    def check_row(self, row: Mapping[str, object]) -> dict:
        """The row as plain Python values in column order; SchemaError if it does not fit."""
        if len(row) != len(self._names) or not self._name_set.issuperset(row):
            missing = [c for c in self._names if c not in row]
            extra = [c for c in row if c not in self._name_set]
            raise SchemaError(
                f"{self.name} row: missing {missing or 'nothing'}, unexpected {extra or 'nothing'}"
            )
        return {c: _value(self.name, c, t, row[c]) for c, t in self.columns}

    def check_frame(self, df: pd.DataFrame) -> pd.DataFrame:
        """The frame with exactly the declared columns and dtypes; SchemaError otherwise."""
        missing = [c for c in self.names if c not in df.columns]
        extra = [c for c in df.columns if c not in self.names]
        if missing or extra:
            raise SchemaError(
                f"{self.name} table: missing {missing or 'nothing'}, "
                f"unexpected {extra or 'nothing'}"
            )
        out = {}
        for c, t in self.columns:
            col = df[c]
            if t == "float64":
                ok = pd.api.types.is_float_dtype(col) or pd.api.types.is_integer_dtype(col)
                ok = ok and not pd.api.types.is_bool_dtype(col)
            elif t == "int64":
                ok = pd.api.types.is_integer_dtype(col) and not pd.api.types.is_bool_dtype(col)
            elif t == "bool":
                ok = pd.api.types.is_bool_dtype(col)
            elif t == "maybe_bool":
                ok = all(_maybe_bool(v) for v in col)
            elif t == "string":
                ok = pd.api.types.is_string_dtype(col) and all(isinstance(v, str) for v in col)
            else:
                ok = all(isinstance(v, (list, tuple, np.ndarray)) for v in col)
            if not ok:
                raise SchemaError(f"{self.name} table: column {c!r} has dtype {col.dtype}, "
                                  f"expected {t}")
            if t == "list":
                out[c] = pd.Series([[float(x) for x in v] for v in col], index=df.index,
                                   dtype=object)
            elif t == "string":
                out[c] = col.astype(object)
            elif t == "maybe_bool":
                out[c] = pd.Series([None if v is None or v != v else bool(v) for v in col],
                                   index=df.index, dtype=object)
            else:
                out[c] = col.astype(t)
        return pd.DataFrame(out, index=df.index)

    def to_arrow(self, df: pd.DataFrame) -> pa.Table:
        """A checked pyarrow table with exactly this schema."""
        df = self.check_frame(df)
        arrays = [pa.array(df[c].tolist(), type=_ARROW[t]) for c, t in self.columns]
        return pa.Table.from_arrays(arrays, schema=self.arrow)

    def arrow_rows(self, rows: Iterable[Mapping[str, object]], *, checked: bool = False
                   ) -> pa.Table:
        """A pyarrow table with exactly this schema from rows (checked unless ``checked``)."""
        rows = list(rows) if checked else [self.check_row(r) for r in rows]
        return pa.Table.from_pylist(rows, schema=self.arrow)

    def frame(self, rows: Iterable[Mapping[str, object]], *, checked: bool = False
              ) -> pd.DataFrame:
        """A frame from rows (checked unless ``checked``); an empty frame keeps the dtypes."""
        rows = list(rows) if checked else [self.check_row(r) for r in rows]
        data = {c: [r[c] for r in rows] for c in self._names}
        cols = {}
        for c, t in self.columns:
            cols[c] = pd.Series(data[c], dtype=(object if t in ("string", "list", "maybe_bool")
                                                else t))
        return pd.DataFrame(cols)


def _maybe_bool(v: object) -> bool:
    """A bool, or nothing (None, or NaN as pandas fills a missing one)."""
    return v is None or isinstance(v, (bool, np.bool_)) or (isinstance(v, float) and v != v)


def _value(table: str, column: str, kind: str, v: object):
    if kind == "maybe_bool":
        if not _maybe_bool(v):
            raise SchemaError(f"{table} row: {column}={v!r} is not a bool or None")
        return None if v is None or v != v else bool(v)
    want = _KINDS[kind]
    if kind == "float64":
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer,
                                                                  np.floating)):
            raise SchemaError(f"{table} row: {column}={v!r} is not a float")
        return float(v)
    if kind == "int64":
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
            raise SchemaError(f"{table} row: {column}={v!r} is not an integer")
        return int(v)
    if kind == "bool":
        if not isinstance(v, (bool, np.bool_)):
            raise SchemaError(f"{table} row: {column}={v!r} is not a bool")
        return bool(v)
    if kind == "list":
        if not isinstance(v, (list, tuple, np.ndarray)):
            raise SchemaError(f"{table} row: {column}={v!r} is not a list of floats")
        return [float(x) for x in v]
    if not isinstance(v, want):
        raise SchemaError(f"{table} row: {column}={v!r} is not a {kind}")
    return v


RESULTS = Schema(
    "results",
    (
        ("problem", "string"),  # problem name, unique within its set
        ("set", "string"),  # problem set: paper, random, singular, infeasible
        ("fingers", "int64"),  # number of contacts k
        ("models", "string"),  # contact models, e.g. "PCWF,PCWF,SFCE"
        ("algorithm", "string"),  # registry name
        ("settings", "string"),  # tolerance setting: low, mid, high
        ("repetition", "int64"),  # 0 .. repeat-1 (warm-up solves are not recorded)
        ("status", "string"),  # verified status: the solver's status or "wrong"
        ("verified", "bool"),  # gfobench.verify accepted the result
        ("iterations", "int64"),
        ("time_s", "float64"),  # setup_s + solve_s: the clock covers the algorithm only
        ("setup_s", "float64"),  # off-line part (0 when reused from the cache)
        ("solve_s", "float64"),  # on-line part
        ("objective", "float64"),  # phi(x) = e0^T x - log det Q(x); inf outside the cone
        ("gap", "float64"),  # phi(x) - phi*; nan without a reference or without x
        ("balance_residual", "float64"),  # ||G x - f_o|| / ||f_o||
        ("cone_margin", "float64"),  # lambda_min(Q(x))
        ("seed", "int64"),  # base seed of the problem set
        ("message", "string"),  # the solver's message (why it stopped)
        ("harness_error", "string"),  # a verifier/reference crash ("" if none): not the solver's
        ("force_max", "float64"),  # the largest |x_n| [N]; nan without x
        ("host", "string"),  # hostname of the machine that measured the row ("": unknown)
        ("host_workers", "int64"),  # workers measuring concurrently on that host (serial: 1)
    ),
    key=("problem", "set", "algorithm", "settings", "repetition"),
    #: files from before a column: unknown host; runs were serial then (one worker)
    defaults={"harness_error": "", "force_max": float("nan"), "host": "", "host_workers": 1},
)

TRAJECTORY = Schema(
    "trajectory",
    (
        ("algorithm", "string"),
        ("settings", "string"),
        ("rate_hz", "float64"),  # control rate: 1 / period
        ("mode", "string"),  # warm (from the previous step's forces) or cold (from scratch)
        ("step", "int64"),  # step index at this rate (t = step / rate_hz)
        ("t", "float64"),  # time along the trajectory [s]
        ("kinematics_s", "float64"),  # the contact kinematics (positions, normals, frames)
        ("setup_s", "float64"),  # the solver's off-line part (0 when cached)
        ("solve_s", "float64"),  # grasp data and solve (GraspController.step)
        ("latency_s", "float64"),  # kinematics_s + solve_s: the control step
        ("deadline_miss", "bool"),  # latency_s > 1 / rate_hz
        ("status", "string"),
        ("verified", "bool"),
        ("iterations", "int64"),
        ("objective", "float64"),
        ("gap", "float64"),  # nan where no reference was computed or without x
        ("warm", "bool"),  # started from the previous step's forces
        ("normal_forces", "list"),  # x_n of every finger [N]
        ("x", "list"),  # the forces x (empty without a result): the next step's warm start
        ("harness_error", "string"),  # a verifier/reference crash ("" if none)
    ),
    key=("algorithm", "settings", "rate_hz", "mode", "step"),
    defaults={"harness_error": "", "mode": "warm", "deadline_miss": False},
)

CONVERGENCE = Schema(
    "convergence",
    (
        ("problem", "string"),
        ("algorithm", "string"),
        ("iteration", "int64"),
        ("elapsed_s", "float64"),
        ("objective", "float64"),
        ("min_eig", "float64"),
        ("x", "list"),
    ),
    key=("problem", "algorithm", "iteration"),
)

GRADIENT_PATH = Schema(
    "gradient_path",
    (
        ("problem", "string"),
        ("step", "int64"),
        ("y", "list"),
        ("lambda_min", "float64"),
    ),
    key=("problem", "step"),
)

FUZZ = Schema(
    "fuzz",
    (
        # the grasp: regenerate it with problems.fuzz_wide.grasp_of(seed, index, generator)
        ("index", "int64"),
        ("category", "string"),
        ("name", "string"),
        ("k", "int64"),  # contacts
        ("models", "string"),
        ("wrench_norm", "float64"),  # |f_o| [N]
        ("size", "float64"),  # max |position| [m]
        ("mu_min", "float64"),
        ("rank_G", "int64"),
        ("cond_GGt", "float64"),
        ("seed", "int64"),
        ("time_limit", "float64"),  # [s] per solve; nan: none
        ("algorithm", "string"),
        # its reference (judge.ReferenceInfo): optimum, infeasible or no reference
        ("reference", "string"),
        ("phi_star", "float64"),
        ("reference_s", "float64"),
        ("reference_message", "string"),
        # the solve; a solve that never returned (hang, stopped, crashed, exception) has
        # nan, 0 (iterations) and None (the maybe_bool claims and checks) for the rest
        ("status", "string"),
        ("message", "string"),
        ("wall_s", "float64"),
        ("solve_s", "float64"),  # setup + on-line
        ("online_s", "float64"),  # the on-line solve (the time-limit contract)
        ("iterations", "int64"),
        ("maxdet", "maybe_bool"),
        ("strict", "maybe_bool"),
        ("exact_cones", "maybe_bool"),
        ("tol", "float64"),
        ("hang", "bool"),  # wall_s > judge.HANG_S, or killed
        ("verdict", "string"),  # judge.VERDICTS
        ("failed", "string"),  # the failed checks, ";"-separated
        ("verify_ok", "maybe_bool"),  # gfobench.verify's verdict, for comparison
        ("verify_error", "string"),
        # the checks of a result with forces (nan / None without x)
        ("balance_rel", "float64"),
        ("balance_abs", "float64"),
        ("force_scale", "float64"),
        ("balance_floor", "maybe_bool"),
        ("cone_rel", "float64"),
        ("phi", "float64"),
        ("balance_ok", "maybe_bool"),
        ("cone_ok", "maybe_bool"),
        ("gap", "float64"),
        ("gap_allowed", "float64"),
        ("gap_ok", "maybe_bool"),
        ("excess", "float64"),  # how far the worst failed check is exceeded
    ),
    key=("index", "algorithm"),
)
#: what a fuzz row holds where its solve did not say (a solve that never returned)
FUZZ_MISSING = {"string": "", "float64": float("nan"), "int64": 0, "maybe_bool": None}

SCHEMAS: dict[str, Schema] = {s.name: s for s in (RESULTS, TRAJECTORY, CONVERGENCE,
                                                 GRADIENT_PATH, FUZZ)}
