"""The per-run progress lines."""


def test_a_run_without_the_calibration_response_shows_its_own():
    import io

    from rich.console import Console

    from demcal.workflow.progress import RichProgress

    buf = io.StringIO()
    p = RichProgress(Console(file=buf, width=200), responses=["angle_silhouette_deg"])
    t = p.start("validation", 2, 0)
    p.advance(t, "confirmation", {"seed": 1}, {"status": "done", "wall_s": 1.0,
                                                "result": {"responses": {"angle_silhouette_deg": 24.5, "x": 1.0}}})
    p.advance(t, "validation", {"seed": 2}, {"status": "done", "wall_s": 1.0,
                                              "result": {"responses": {"qualified_rate": 0.875}}})
    p.stop()
    out = buf.getvalue()
    assert "angle_silhouette_deg=24.5 " in out and "x=1" not in out
    assert "qualified_rate=0.875" in out and "None" not in out


def test_each_printed_value_carries_its_unit():
    import io

    from rich.console import Console

    from demcal.cli.workflow_cmds import _response_units
    from demcal.workflow.config import load
    from demcal.workflow.progress import RichProgress

    proj = load("examples/pakchoi_ccd/project.toml", profile="quick")
    units = _response_units(proj)
    assert units["qualified_rate"] == "%" and units["angle_silhouette_deg"] == "deg"
    buf = io.StringIO()
    p = RichProgress(Console(file=buf, width=200), responses=["angle_silhouette_deg"], units=units)
    t = p.start("validation", 2, 0)
    p.advance(t, "confirmation", {"seed": 1}, {"status": "done", "wall_s": 1.0,
                                                "result": {"responses": {"angle_silhouette_deg": 24.5}}})
    p.advance(t, "validation", {"seed": 2}, {"status": "done", "wall_s": 1.0,
                                              "result": {"responses": {"qualified_rate": 87.5, "missed_rate": None}}})
    p.stop()
    out = buf.getvalue()
    assert "angle_silhouette_deg=24.5 deg" in out
    assert "qualified_rate=87.5 %" in out and "missed_rate=None" in out and "None %" not in out
