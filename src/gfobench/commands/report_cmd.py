"""``gfobench report DIR``: rebuild DIR/report.md and its figures from the stored results."""

from __future__ import annotations


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "report", help="rebuild the report of a results directory",
        description="Rebuild DIR/report.md and its PNG figures from the results stored in DIR "
                    "(no solver is run).")
    p.add_argument("dir", nargs="?", default="results",
                   help="results directory (default results/)")
    p.add_argument("--csv", action="store_true",
                   help="also write results.csv, trajectory.csv and summary.csv into DIR")
    p.set_defaults(func=handle)


def handle(args) -> int:
    from gfobench.report.build import build
    from gfobench.report.csv_export import write_csv
    from gfobench.report.data import load

    print(f"report: {build(args.dir)}")
    if args.csv:
        for path in write_csv(load(args.dir), args.dir):
            print(f"csv: {path}")
    return 0
