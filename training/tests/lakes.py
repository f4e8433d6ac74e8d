"""Lakes of known geometry for exact tests."""

import numpy as np

from training.sim.maps import DepthMap


def strip_lake() -> DepthMap:
    """40 x 20 m: land for y < 4 m, a 1.5 m-deep safe strip for 4 <= y < 12,
    water deeper than L_d = 3 m for y >= 12. Known geometry for exact tests."""
    res = 0.1
    h, w = 200, 400
    y = (np.arange(h) + 0.5) * res
    depth = np.empty((h, w), dtype=np.float32)
    depth[:] = np.where(y < 4.0, -0.5, np.where(y < 12.0, 1.5, 5.0))[:, None]
    return DepthMap(depth=depth, resolution_m=res, name="strip")
