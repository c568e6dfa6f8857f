"""Obviously-correct O(N^2) pair search used only to check the engine's cell lists."""

import numpy as np


def pairs_within(pos, rad, skin):
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    cut = rad[:, None] + rad[None, :] + skin
    i, j = np.nonzero(np.triu(d < cut, k=1))
    return set(zip(i.tolist(), j.tolist(), strict=True))
