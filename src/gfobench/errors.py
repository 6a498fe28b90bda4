"""The package's own exceptions: library errors never leak past these."""


class GfobenchError(Exception):
    """Base class of every error gfobench raises on purpose."""


class InvalidProblem(GfobenchError, ValueError):
    """A grasp problem (contacts, wrench, weights or file) that is malformed.

    The message names the contact index and the field, e.g. ``contact 2: normal is zero``.
    """


class UnknownAlgorithm(GfobenchError, KeyError):
    """An algorithm name that is not in the registry."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable
        return str(self.args[0]) if self.args else "unknown algorithm"
