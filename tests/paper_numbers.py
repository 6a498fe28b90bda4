"""Numbers printed in the paper (Example 1), shared by the tests."""

from gfobench.problems.paper_printed import G_PRINTED, S3

__all__ = ["G_PRINTED", "S3"]
