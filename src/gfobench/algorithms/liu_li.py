"""Algorithm 2 (Liu & Li): initial point by HTL phase I where it is nonsingular and by the
gradient method where it is singular, then the max-det problem (15) by damped Newton."""

from __future__ import annotations

from gfobench.algorithms.base import Option
from gfobench.algorithms.initial_point import initial_point
from gfobench.algorithms.maxdet_solver import NewtonMaxDet


class LiuLi(NewtonMaxDet):
    name = "liu-li"
    description = "Liu-Li Algorithm 2: phase I or gradient initial point, then max-det Newton"
    OPTIONS = (
        Option("h", float, None, "Algorithm 1's fixed step (None: steepest ascent, Polyak step)",
               nullable=True),
        Option("gradient_start", str, "identity", "Algorithm 1's y(0) on singular grasps: the "
               "rank test's direction y_I (identity) or the paper's y(0) = 0 (zero)",
               choices=("identity", "zero")),
    )

    def initial(self, problem, start, deadline):
        return initial_point(problem, start, on_singular="gradient", deadline=deadline,
                             h=self.options["h"], gradient_start=self.options["gradient_start"])
