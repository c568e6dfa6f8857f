"""Layer 0: shared vocabulary (errors, units, RNG, atomic I/O). No domain logic."""
