"""Named records passed to the kernels, and the kernels' integer codes: each order written once.

Numba types a ``NamedTuple`` of arrays like a tuple, so the records cost nothing in the
kernels; the host builds them by name and the kernels unpack them by name or position.

The pair tables' record is demcal.contact.tables.PairTable (re-exported here).

>>> PAIR_FIELDS[3:6]
('static_friction', 'rolling_friction', 'surface_energy')
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from demcal.contact.models import TANGENTIAL
from demcal.contact.tables import COLUMN, PAIR_FIELDS, PairTable  # noqa: F401  (re-exported)
from demcal.engine.kernels.rolling import HISTORY as _ROLLING_HISTORY
from demcal.engine.kernels.rolling import ROLLING

# history columns of a pair / wall contact: tangential (3) then the widest rolling model (3)
HISTORY_COLUMNS = TANGENTIAL["mindlin"].history + _ROLLING_HISTORY
# a wall contact's history row: the same columns, then its force and torque on the particle (wall loads)
WALL_HISTORY_COLUMNS = HISTORY_COLUMNS + 6
ROLLING_NONE = ROLLING["none"].code
ROLLING_STANDARD = ROLLING["standard"].code
ROLLING_EPSD = ROLLING["epsd"].code
ROLLING_STANDARD_LIMITED = ROLLING["standard_limited"].code

# columns of the stacked pair-coefficient array coef[a, b, :] (contact.tables.stacked)
C_E_STAR = COLUMN["E_star"]
C_G_STAR = COLUMN["G_star"]
C_BETA = COLUMN["beta"]
C_MU_S = COLUMN["static_friction"]
C_MU_R = COLUMN["rolling_friction"]
C_GAMMA = COLUMN["surface_energy"]
C_K_ROLL = COLUMN["rolling_stiffness"]
C_C_ROLL = COLUMN["rolling_damping_coefficient"]


class ContactSwitches(NamedTuple):
    """Model choices of a run (engine.simulation.ContactOptions plus the rolling model code)."""

    rolling_model: int
    rolling_damping: float
    clip_normal: bool
    coulomb_on_total: int  # bit 0: Coulomb limit on |F_n| total; bit 1: rolling limit on |F_n| total
    reduced_lever: bool


class Walls(NamedTuple):
    """Every wall element (plane, plate, frustum, disc, triangle) as rows of arrays.

    kind (nw,) WALL_*; origin, e1, e2, e3 (nw, 3) frame (triangles: a, b - a, c - a, normal);
    params (nw, 3); mat (nw,) material index; vel (nw, 3) m/s; ang (nw,) rad/s about axis
    (nw, 3) through point (nw, 3); start, end (nw,) motion window (s); active (nw,) 1 inside the
    window; hist (n, nw, HISTORY_COLUMNS) contact history of every particle with every wall;
    cand_start (n+1), cand: CSR rows of the walls each particle can reach before the next
    neighbour rebuild (kernels.walls.wall_candidates; the CPU visits only these).
    """

    kind: np.ndarray
    origin: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    e3: np.ndarray
    params: np.ndarray
    mat: np.ndarray
    vel: np.ndarray
    ang: np.ndarray
    axis: np.ndarray
    point: np.ndarray
    start: np.ndarray
    end: np.ndarray
    active: np.ndarray
    hist: np.ndarray
    cand_start: np.ndarray
    cand: np.ndarray


class Neighbours(NamedTuple):
    """Half Verlet list (j > i) in CSR form with its transpose and per-entry results.

    start (n+1), j (m) int32; rev_start (n+1), rev_k (m): entries k with j[k] == p, per p;
    hist (m, HISTORY_COLUMNS); pf (m, 3) force on i; pti, ptj (m, 4) torques on i and j plus
    the limited type-A rolling budget.
    """

    start: np.ndarray
    j: np.ndarray
    rev_start: np.ndarray
    rev_k: np.ndarray
    hist: np.ndarray
    pf: np.ndarray
    pti: np.ndarray
    ptj: np.ndarray


class Bodies(NamedTuple):
    """Rigid clumps: pos, vel (nb, 3); q (nb, 4) w x y z; L (nb, 3) space-frame angular
    momentum; omega (nb, 3); mass (nb,); inertia (nb, 3) principal; start (nb+1), members:
    CSR rows of each body; offset (rows, 3) body-frame offsets of the rows."""

    pos: np.ndarray
    vel: np.ndarray
    q: np.ndarray
    L: np.ndarray
    omega: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    start: np.ndarray
    members: np.ndarray
    offset: np.ndarray


STATUS_OK = 0
STATUS_REBUILD = 1
STATUS_NAN = 2
STATUS_OVERLAP = 3
STATUS_LOST = 4

WALL_PLANE = 0
WALL_PLATE = 1
WALL_FRUSTUM = 2
WALL_DISC = 3
WALL_TRIANGLE = 4  # origin = vertex a, e1 = b - a, e2 = c - a, e3 = unit normal, params[0] = mesh id

TRI_FACE = 0
TRI_EDGE = 1
TRI_VERTEX = 2

TORQUE_COLS = 4  # torque (3) + limited type-A rolling budget sum mu_r F_n r_c (N m)
