"""What a foreign solver's call costs, learned from the calls seen, so a deadline is kept
where the solver's own limit does not cover the whole call.

cvxpy canonicalizes and unpacks outside the solver's clock (``overhead_s``), SCS overshoots
short limits and proxsuite has no time limit at all (``unit_s``: seconds per outer
iteration, to cap ``max_iter``).  A deadline shorter than the fastest call seen
(``fastest_s``) is not started: the solve returns ``time_limit`` at once.  The estimates are
conservative: the fastest call is a minimum, the others a maximum that decays by ``DECAY``
per call (a slow outlier is forgotten in a few dozen calls).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

DECAY = 0.95


@dataclass
class CallCost:
    """Learned cost of one solver's call on one problem structure (seconds)."""

    fastest_s: float = math.inf  # the fastest whole call seen
    overhead_s: float = 0.0  # the part outside the solver's own clock (decaying maximum)
    unit_s: float = 0.0  # seconds per iteration beyond ``fastest_s`` (decaying maximum)

    def observe(self, wall: float, *, inside: float | None = None, units: int = 0) -> None:
        """A call took ``wall`` seconds, ``inside`` of them on the solver's own clock, in
        ``units`` iterations."""
        self.fastest_s = min(self.fastest_s, wall)
        if inside is not None and math.isfinite(inside):
            self.overhead_s = max(wall - inside, DECAY * self.overhead_s, 0.0)
        if units > 0:
            self.unit_s = max((wall - self.fastest_s) / units, DECAY * self.unit_s)

    def hopeless(self, remaining: float | None) -> bool:
        """True when ``remaining`` seconds cannot hold even the fastest call seen."""
        return remaining is not None and ((math.isfinite(self.fastest_s)
                                           and remaining < self.fastest_s)
                                          or remaining <= self.overhead_s)

    def solver_limit(self, remaining: float | None, floor: float = 1e-5) -> float | None:
        """The solver's own time limit: what is left once the overhead is paid."""
        return None if remaining is None else max(remaining - self.overhead_s, floor)

    def iterations(self, remaining: float | None, max_iter: int) -> int:
        """``max_iter`` capped to the iterations ``remaining`` seconds hold (at least 1)."""
        if remaining is None or self.unit_s <= 0 or not math.isfinite(self.fastest_s):
            return max_iter
        return max(1, min(max_iter, int((remaining - self.fastest_s) / self.unit_s)))

    def message(self, remaining: float) -> str:
        return (f"not started: {1e3 * remaining:.1f} ms left, the fastest call seen took "
                f"{1e3 * self.fastest_s:.1f} ms (overhead outside the solver's clock "
                f"{1e3 * self.overhead_s:.1f} ms)")
