"""``gfobench report DIR``: rebuild DIR/report.md and its figures from the stored results."""

from __future__ import annotations


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "report", help="rebuild the report of a results directory",
        description="Rebuild DIR/report.md and its PNG figures from the results stored in DIR "
                    "(no solver is run).")
    p.add_argument("dir", nargs="?", default="results", help="results directory (default results/)")
    p.set_defaults(func=handle)


def handle(args) -> int:
    from gfobench.report.build import build

    print(f"report: {build(args.dir)}")
    return 0
