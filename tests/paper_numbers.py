"""Numbers printed in the paper (Example 1), shared by the tests."""

import numpy as np

S3 = np.sqrt(3.0)
# Example 1's grasp map, exactly as printed (sqrt(3)/2, 1/2, 1/10, 1/20)
G_PRINTED = np.array([
    [0, S3 / 2, 1 / 2, 0, 0, -1, 0, -S3 / 2, 1 / 2],
    [0, -1 / 2, S3 / 2, 0, 1, 0, 0, -1 / 2, -S3 / 2],
    [1, 0, 0, 1, 0, 0, 1, 0, 0],
    [-S3 / 20, 0, 0, 0, 0, 0, S3 / 20, 0, 0],
    [1 / 20, 0, 0, -1 / 10, 0, 0, 1 / 20, 0, 0],
    [0, 1 / 10, 0, 0, 1 / 10, 0, 0, 1 / 10, 0],
])
