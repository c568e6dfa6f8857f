"""Helpers for single-contact tests: run a two-body impact and trace the contact."""

from __future__ import annotations

import numpy as np

import demcal as dc


def trace(sim: dc.Simulation, duration: float, overlap_of) -> dict:
    """Run ``duration`` while recording, every step, time, overlap and |force on particle 0|."""
    rows = []

    def cb(s):
        st = s.state()
        rows.append((st.time, overlap_of(st), float(np.linalg.norm(st.forces[0]))))

    sim.run(duration=duration, callback=cb, callback_interval=sim.time_step)
    a = np.array(rows)
    return {"t": a[:, 0], "overlap": a[:, 1], "force": a[:, 2]}


def contact_summary(tr: dict, dt: float) -> dict:
    """Duration (s), max overlap (m) and max force (N) of the (single) contact in a trace."""
    inside = tr["overlap"] > 0
    idx = np.flatnonzero(inside)
    # contact begins/ends between samples: take the mid-points of the crossing steps
    duration = (idx[-1] - idx[0] + 1) * dt
    return {"duration": duration, "max_overlap": tr["overlap"].max(), "max_force": tr["force"][inside].max()}
