"""demcal design / analyze / optimize on the command line."""

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from demcal.cli.main import app

REF = Path(__file__).resolve().parents[1] / "reference"
runner = CliRunner()
SEED002_FACTORS = ["-f", "X1", "-f", "X2", "-f", "X3", "-f", "X4"]


def _run(*args):
    res = runner.invoke(app, [str(a) for a in args])
    return res


def test_help_lists_doe_commands():
    res = _run("--help")
    assert res.exit_code == 0
    for cmd in ("design", "analyze", "optimize"):
        assert cmd in res.output


@pytest.mark.parametrize("kind,args,runs", [
    ("pb", ["--centre", "1"], 13),
    ("bbd", ["--centre", "5"], 29),
    ("ccd", ["--centre", "5"], 29),
    ("factorial", ["--centre", "2"], 18),
    ("lhs", ["--runs", "10"], 10),
])
def test_design_writes_csv_with_coding(tmp_path, kind, args, runs):
    out = tmp_path / "d.csv"
    facs = ["-f", "A=0.1:0.6", "-f", "B=5:15", "-f", "C=0.001:0.03", "-f", "D=0:1"]
    res = _run("design", kind, *facs, *args, "-o", out, "--seed", "2", "-r", "angle")
    assert res.exit_code == 0, res.output
    text = out.read_text()
    assert text.startswith("# demcal-design ")
    df = pd.read_csv(out, comment="#")
    assert len(df) == runs and "angle" in df.columns


def test_analyze_json_reproduces_seed002_table7(tmp_path):
    res = _run("analyze", REF / "seed002" / "table6_bbd.csv", "-r", "alpha1", *SEED002_FACTORS,
               "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["coding"]["X3"] == {"low": 0.001, "high": 0.03, "source": "column min/max"}
    (r,) = out["results"]
    anova = {row["Source"]: row for row in r["anova"]}
    assert round(anova["X2"]["Sum of Squares"], 2) == 276.38
    assert round(anova["Lack of Fit"]["p-value"], 4) == 0.1300
    assert anova["Residual"]["F-value"] is None  # blank cell, not NaN
    assert anova["Pure Error"]["df"] == 4
    assert round(r["fit_statistics"]["C.V. %"], 2) == 4.87
    assert isinstance(r["actual_equation"]["X3*X4"], float)


def test_analyze_reduce_gives_eq5_and_plots(tmp_path):
    res = _run("analyze", REF / "seed002" / "table6_bbd.csv", "-r", "alpha2", *SEED002_FACTORS,
               "--reduce", "0.05", "--json", "--plots", tmp_path / "figs")
    assert res.exit_code == 0, res.output
    eq = json.loads(res.stdout)["results"][0]["actual_equation"]
    assert round(eq["X3*X4"], 3) == -4292.509
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == [
        "alpha2_contour.png", "alpha2_diagnostics.png", "alpha2_perturbation.png",
        "alpha2_surface.png"]


def test_analyze_uses_recorded_coding_so_ccd_axial_is_alpha(tmp_path):
    out = tmp_path / "ccd.csv"
    assert _run("design", "ccd", "-f", "A=0:1", "-f", "B=10:20", "--centre", "5",
                "--standard-order", "-o", out).exit_code == 0
    df = pd.read_csv(out, comment="#")
    df["y"] = 1 + df.A + (df.B - 15) ** 2 / 25 + 0.01 * (df.index % 3)
    header = out.read_text().splitlines()[0]
    out.write_text(header + "\n" + df.to_csv(index=False))
    res = _run("analyze", out, "-r", "y", "--json")
    assert res.exit_code == 0, res.output
    o = json.loads(res.stdout)
    assert o["coding"]["A"]["source"] == "recorded in file"
    assert o["coding"]["A"]["high"] == 1.0  # not the axial column max 1.207
    # --factor beats the header
    res = _run("analyze", out, "-r", "y", "-f", "A=0:2", "-f", "B", "--json")
    assert json.loads(res.stdout)["coding"]["A"] == {"low": 0.0, "high": 2.0, "source": "--factor"}


def test_analyze_screening_seed001(tmp_path):
    res = _run("analyze", REF / "seed001" / "table2_pb_powder.csv", "-r", "angle",
               "--model", "screening", "--json", "--plots", tmp_path)
    assert res.exit_code == 0, res.output
    eff = {r["Term"]: r for r in json.loads(res.stdout)["results"][0]["effects"]}
    assert round(eff["C_s"]["p-value"], 4) == 0.0032
    assert (tmp_path / "angle_pareto.png").exists()


def test_optimize_target(tmp_path):
    res = _run("optimize", REF / "seed002" / "table6_bbd.csv", "-g", "alpha1=target:20.41",
               *SEED002_FACTORS, "--reduce", "0.05", "--solutions", "3", "--json")
    assert res.exit_code == 0, res.output
    sols = json.loads(res.stdout)["solutions"]
    assert len(sols) == 3
    assert all(abs(s["predictions"]["alpha1"] - 20.41) < 0.01 for s in sols)


def test_bad_input_messages(tmp_path):
    res = _run("analyze", REF / "seed002" / "table6_bbd.csv", "-r", "alpha9")
    assert res.exit_code == 2 and "alpha9" in res.output
    res = _run("analyze", REF / "seed002" / "table6_bbd.csv", "-r", "alpha1", "-f", "X9=0:1")
    assert res.exit_code == 2 and "X9" in res.output
    bad = tmp_path / "gap.csv"
    shutil.copy(REF / "seed002" / "table6_bbd.csv", bad)
    df = pd.read_csv(bad)
    df.loc[2, "alpha1"] = None
    df.to_csv(bad, index=False)
    res = _run("analyze", bad, "-r", "alpha1", *SEED002_FACTORS)
    assert res.exit_code == 2 and "row(s) [3]" in res.output
    res = _run("design", "bbd", "-f", "A=0:1", "-f", "B=0:1", "-o", tmp_path / "x.csv")
    assert res.exit_code == 2 and "3 to 7" in res.output
