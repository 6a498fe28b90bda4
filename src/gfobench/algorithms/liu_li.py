"""Algorithm 2 (Liu & Li): initial point by HTL phase I where it is nonsingular and by the
gradient method where it is singular, then the max-det problem (15) by damped Newton."""

from __future__ import annotations

from gfobench.algorithms.initial import initial_point
from gfobench.algorithms.maxdet_solver import NewtonMaxDet


class LiuLi(NewtonMaxDet):
    name = "liu-li"
    description = "Liu-Li Algorithm 2: phase I or gradient initial point, then max-det Newton"

    def initial(self, problem, start, deadline):
        return initial_point(problem, start=start, deadline=deadline,
                             h=self.options.get("h"))
