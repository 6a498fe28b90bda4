"""The ``gfobench`` command: inspect, solve, run, report, list.

Every expected error (bad file, unknown algorithm, bad option) is one line on stderr and
exit code 2; no traceback reaches the user.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from gfobench import commands
from gfobench.errors import GfobenchError
from gfobench.threads import single_threaded
from gfobench.version import __version__


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse exits 2 already; keep the message one line
        self.exit(2, f"gfobench: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="gfobench", description=(__doc__ or "gfobench").splitlines()[0])
    p.add_argument("--version", action="version", version=_version())
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    commands.register(sub)
    return p


def _version() -> str:
    return f"gfobench {__version__}"


def _compile_notice(command: str) -> None:
    """Say once, before the first run compiles the numba kernels, that it will take a while."""
    if command in ("list", "report", "compare", "export"):
        return
    from gfobench.kernels.cache import compiled

    if not compiled():
        print("gfobench: compiling the numba kernels (first run after an install or update; "
              "about a minute, then cached)...", file=sys.stderr, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _compile_notice(args.command)
    try:
        # small dense problems: threaded BLAS only adds contention (and noise to timings)
        with single_threaded():
            return int(args.func(args) or 0)
    except (GfobenchError, OSError) as exc:
        msg = str(exc).replace("\n", " ")
        print(f"gfobench {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("gfobench: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
