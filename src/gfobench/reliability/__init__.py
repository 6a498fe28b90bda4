"""Reliability of the solvers on adversarial grasps (issue 10): judging every solve in the
problem's own scale (``judge``), the watchdog worker pool of the fuzz run (``pool``) and the
table per algorithm and category (``table``).  Used by ``scripts/fuzz.py`` and the tests.

A judge, beside ``verify`` and ``reference``: it imports problems, algorithms, reference
and verify only.
"""

from gfobench.reliability.judge import VERDICTS, ReferenceInfo, judge, reference_info
from gfobench.reliability.pool import FuzzPool, solve_and_judge
from gfobench.reliability.table import frame, markdown, summarize, worst

__all__ = ["VERDICTS", "FuzzPool", "ReferenceInfo", "frame", "judge", "markdown",
           "reference_info", "solve_and_judge", "summarize", "worst"]
