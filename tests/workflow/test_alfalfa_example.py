"""examples/alfalfa: five project files (seeds, powder, three seed-powder sweeps) load in every profile."""

import re
import tomllib
from pathlib import Path

import pytest

from demcal.workflow import config

FOLDER = Path(__file__).resolve().parents[2] / "examples" / "alfalfa"
PARTS = ["seeds", "powder", "rebound", "slide", "roll"]


@pytest.mark.parametrize("part", PARTS)
def test_alfalfa_parts_load_in_every_profile(part):
    path = FOLDER / f"{part}.toml"
    for prof in [None, *tomllib.loads(path.read_text()).get("profiles", {})]:
        p = config.load(path, profile=prof)
        assert p.targets
        if part in ("seeds", "rebound", "slide", "roll"):
            assert p.experiment.shape["spheres"] == 7


def test_run_script_runs_every_part():
    text = (FOLDER / "run.sh").read_text()
    assert all(p in text for p in PARTS)


def test_table1_ranges_contain_the_papers_optimum():
    seeds = config.load(FOLDER / "seeds.toml").parameters
    for name, v in (("C_m", 0.188), ("D_m", 0.684), ("G_m", 0.371)):
        assert seeds[name].low < v < seeds[name].high
    powder = config.load(FOLDER / "powder.toml")
    assert powder.parameters["B_s"].low < 0.887 < powder.parameters["B_s"].high


def test_powder_ranges_leave_table1_where_a_resting_heap_stands_columns():
    # README.md "Type A and the resting heap": with a rolling law that holds a heap, Table 1's
    # mu_r 0.25-0.45 and gamma 0.1-0.3 J/m^2 stand columns in the quick nozzle (pilot piles, 2026-12-24);
    # the paper's values (0.319, 0.162) lie above the ranges used, and the rolling law is the limited one
    powder = config.load(FOLDER / "powder.toml")
    assert powder.experiment.rolling_model == "standard_limited"
    for name, v in (("C_s", 0.319), ("G_s", 0.162)):
        assert powder.parameters[name].high < v
    assert powder.parameters["G_s"].low == 0.0


def test_roll_part_rolls_a_chain_seed():
    # the roll-out's seed must roll: a straight chain (README.md: the plane fit stops by impacts)
    shape = config.load(FOLDER / "roll.toml").experiment.shape
    assert shape["arrangement"] == "chain" and shape["outline"] == "ellipsoid"


@pytest.mark.parametrize("line, key", [('orientation = 5', "experiment.params.orientation"),
                                       ('orientation = "diagonal"', "orientation"),
                                       ('arrangement = "grid"', "experiment.shape.arrangement")])
def test_text_choices_are_checked_on_load(tmp_path, line, key):
    text = (FOLDER / "slide.toml").read_text()
    name = line.split()[0]
    if re.search(rf"^{name} =", text, flags=re.M):  # replace the part's own setting
        text = re.sub(rf"^{name} =.*$", line, text, count=1, flags=re.M)
    else:
        table = "[experiment.shape]" if name == "arrangement" else "[experiment.params]"
        text = text.replace(table, f"{table}\n{line}", 1)
    bad = tmp_path / "slide.toml"
    bad.write_text(text)
    with pytest.raises(config.ConfigError, match=key):
        config.load(bad)


@pytest.mark.parametrize(("part", "pile_sd"), [("seeds", 4.42), ("powder", 1.75)])
def test_quick_confirmation_mean_is_sharper_than_its_band(part, pile_sd):
    # pile SDs measured at the optimum (seeds 2026-12-23, 44 piles; powder 2026-12-24, 12 resting heaps);
    # 12 seeds piles left the mean's 95 % interval +-2.39 deg against a +-1.64 deg band, so a pass could
    # not be told from luck
    from demcal.workflow.stages import _mean_interval

    project = config.load(FOLDER / f"{part}.toml", profile="quick")
    conf = project.stages.confirmation
    band = conf.tolerance_percent / 100 * project.targets["angle_silhouette_deg"].value
    ci, _ = _mean_interval(pile_sd, conf.replicates, band)
    assert ci <= band, (part, conf.replicates, ci, band)
