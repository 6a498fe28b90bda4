"""The public real-time calls on the user's clock beside their kernels, printed.

Run: ``python benchmarks/measure_public_calls.py [rounds] [--json FILE]``; what is measured
and how: ``gfobench.bench.public_calls`` (the same tables ``gfobench run`` stores).
"""

from __future__ import annotations

import json
import sys

from gfobench.bench.public_calls import measure


def _print(name: str, row: dict) -> None:
    print(f"## {name}")
    for key, v in row.items():
        if isinstance(v, dict):  # a solve's back-to-back table
            _print(f"{name}, {key}", v)
        elif isinstance(v, (tuple, list)):
            print(f"  {key:28s} {v[0]:8.3f}  [{v[1]:.3f}, {v[2]:.3f}]")
        else:
            print(f"  {key:28s} {v:10.2f}")


def main(rounds: int = 30, out: str | None = None) -> None:
    res = measure(rounds)
    for name, row in res["tables"].items():
        _print(name, row)
    if out:
        with open(out, "w") as fh:
            json.dump(res, fh, indent=1)


if __name__ == "__main__":
    args = sys.argv[1:]
    path = args[args.index("--json") + 1] if "--json" in args else None
    nums = [int(a) for a in args if a.isdigit()]
    main(*(nums[:1] or [30]), out=path)
