"""benchmarks/bench_bayes.py ``examples``: the counting rule (search simulations compared, confirmation
piles apart and equal), the bayesian budget and its centre replicates, on stand-in runs (no DEM)."""

import importlib.util
from pathlib import Path
from types import SimpleNamespace

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_bayes.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_bayes", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class _Res:
    def __init__(self, stages, project=None):
        self._stages, self.project = stages, project

    def stage(self, name):
        return self._stages.get(name)


def _fake(search, conf, within, extra_seen, **kw):
    design = SimpleNamespace(point_type=("edge",) * 12 + ("centre",) * 3)
    rs = SimpleNamespace(summary={"factors": ["X2", "X3", "X4"]}, design=design)
    bay = SimpleNamespace(summary={"stopped": "budget", "posterior": {}, "best": {}, "verdicts": {}, "targets": {}})
    project = SimpleNamespace(targets={"angle_silhouette_deg": SimpleNamespace(sd=None)})

    def run(example, work, workers, extra=""):
        extra_seen.append(extra)
        bayes = bool(extra)
        n = search[bayes]
        return {"result": _Res({"response_surface": rs, "bayesian": bay}, project), "simulations": n + conf[bayes],
                "search": n, "confirmation_runs": conf[bayes], "job_status": {"done": n + conf[bayes]},
                "per_stage": {"design": n, "confirmation": conf[bayes]}, "wall_s": 1.0,
                "confirmation": {"mean": 20.0, "sd": 1.0, "n": conf[bayes], "target": 20.41,
                                 "relative_error_percent": 2.0, "within_tolerance": within, "tolerance_percent": 5.0},
                "verdict": "v"}
    return run


def test_budget_is_half_the_rsm_search_and_the_centre_is_replicated_as_the_rsm_design_does(tmp_path, monkeypatch):
    b = _bench()
    seen = []
    monkeypatch.setattr(b, "_run_example", _fake({False: 15, True: 7}, {False: 20, True: 20}, True, seen))
    out = b.examples(["rapeseed"], 2, 0.6, None, work=tmp_path)["rapeseed"]
    extra = seen[1]
    assert "max_runs = 7" in extra          # floor(15 / 2): the 20 confirmation piles are not in it
    assert "replicates = 3" in extra        # the Box-Behnken's 3 centre points
    assert "initial_runs = 4" in extra      # k + 1 distinct points + 3 replicates = the budget
    assert out["pass"] is True
    assert "| 7 (7 + 20) | 20 |" in b._table({"rapeseed": out})


def test_more_than_half_the_search_or_unequal_confirmations_fail(tmp_path, monkeypatch):
    b = _bench()
    monkeypatch.setattr(b, "_run_example", _fake({False: 15, True: 8}, {False: 20, True: 20}, True, []))
    assert b.examples(["rapeseed"], 2, 0.6, None, work=tmp_path / "a")["rapeseed"]["pass"] is False
    monkeypatch.setattr(b, "_run_example", _fake({False: 15, True: 7}, {False: 20, True: 3}, True, []))
    out = b.examples(["rapeseed"], 2, 0.6, None, work=tmp_path / "b")["rapeseed"]
    assert out["pass"] is False and "NOT the same" in out["counting"]
    monkeypatch.setattr(b, "_run_example", _fake({False: 15, True: 7}, {False: 20, True: 20}, False, []))
    assert b.examples(["rapeseed"], 2, 0.6, None, work=tmp_path / "c")["rapeseed"]["pass"] is False
