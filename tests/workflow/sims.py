"""Small simulators for the python:/command: kind tests (importable by worker processes)."""

import json
import sys


def wrong_name(values):
    return {"other_response": 1.0}


def raises(values):
    if values["mu_s"] > 0.85:
        raise RuntimeError(f"simulated blow-up at mu_s = {values['mu_s']}")
    return {"angle_deg": 20.0 + 10.0 * values["mu_s"]}


def curved(values):
    """A response higher at the centre than at the corners: 25 + 2 x + z - 4 x^2 (coded x, z)."""
    x, z = (values["mu_s"] - 0.5) / 0.3, (values["mu_r"] - 0.07) / 0.05  # the test ranges 0.2-0.8, 0.02-0.12
    return {"angle_deg": 25.0 + 2.0 * x + z - 4.0 * x * x}


def not_a_dict(values):
    return [1.0]


def main(argv):
    """``python sims.py MU_S MU_R SEED OUT``: writes {"angle_deg": ...} to OUT; MU_S > 0.85 exits 3."""
    mu_s, mu_r, seed, out = float(argv[0]), float(argv[1]), int(argv[2]), argv[3]
    if mu_s > 0.85:
        print("mu_s too high for this rig", file=sys.stderr)
        return 3
    with open(out, "w") as fh:
        json.dump({"responses": {"angle_deg": 10 + 20 * mu_s + 80 * mu_r + 1e-3 * seed}}, fh)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
