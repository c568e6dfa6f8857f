"""Overlap-free acceptance of candidate particle positions (sequential by nature)."""

import numpy as np
from numba import njit


@njit(cache=True)
def accept_candidates(cand, crad, good, fixed_pos, fixed_rad):
    """Greedy acceptance: candidate k is kept if ``good[k]`` and it overlaps neither a fixed
    sphere nor an earlier accepted candidate. Returns a boolean mask."""
    n = cand.shape[0]
    acc = np.zeros(n, np.bool_)
    kept = np.empty(n, np.int64)
    nk = 0
    for k in range(n):
        if not good[k]:
            continue
        x, y, z, r = cand[k, 0], cand[k, 1], cand[k, 2], crad[k]
        ok = True
        for q in range(fixed_pos.shape[0]):
            dx, dy, dz = x - fixed_pos[q, 0], y - fixed_pos[q, 1], z - fixed_pos[q, 2]
            s = r + fixed_rad[q]
            if dx * dx + dy * dy + dz * dz < s * s:
                ok = False
                break
        if ok:
            for p in range(nk):
                q = kept[p]
                dx, dy, dz = x - cand[q, 0], y - cand[q, 1], z - cand[q, 2]
                s = r + crad[q]
                if dx * dx + dy * dy + dz * dz < s * s:
                    ok = False
                    break
        if ok:
            acc[k] = True
            kept[nk] = k
            nk += 1
    return acc
