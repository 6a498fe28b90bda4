"""Number and table formatting of the report (markdown)."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path


def read_json(path: Path) -> dict | None:
    """The JSON file at ``path``, or None when it is absent or unreadable (a report is
    built from whatever a run stored)."""
    try:
        return json.loads(path.read_text()) if path.exists() else None
    except (OSError, ValueError):
        return None


def fmt_ms(v: float) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v * 1e3:.3g}"


def fmt_num(v: float, fmt: str = ".3g") -> str:
    return "–" if v is None or not math.isfinite(v) else format(v, fmt)


def fmt_gap(v: float) -> str:
    if v is None or math.isnan(v):
        return "–"
    return "inf" if math.isinf(v) else f"{v:.1e}"


def fmt_pct(v: float) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{100 * v:.0f}%"


def md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |" for r in rows]
    return "\n".join(lines)
