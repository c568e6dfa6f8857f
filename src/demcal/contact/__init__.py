"""Layer 3: contact physics (pure laws, per-pair tables, time step). Backend-agnostic, no numba."""
