"""Run store: keys, atomic records, resume keeps results, failures recorded with their message."""

import sqlite3

import pytest

from demcal._version import __version__
from demcal.workflow import RunStore, job_key


def test_key_depends_on_experiment_parameters_seed_version():
    base = job_key({"kind": "a"}, {"x": 1.0}, 0)
    assert base == job_key({"kind": "a"}, {"x": 1.0}, 0)
    assert len({base, job_key({"kind": "b"}, {"x": 1.0}, 0), job_key({"kind": "a"}, {"x": 2.0}, 0),
                job_key({"kind": "a"}, {"x": 1.0}, 1),
                job_key({"kind": "a"}, {"x": 1.0}, 0, version=__version__ + "x")}) == 5


def test_record_survives_reopen_and_jobs_are_shared_between_stages(tmp_path):
    path = tmp_path / "runs.sqlite"
    with RunStore(path) as s:
        k = s.add_job("rsm", 0, {"kind": "a"}, {"x": 1.0}, seed=1)
        s.record(k, {"status": "done", "result": {"responses": {"y": 3.0}}, "wall_s": 0.5, "host": "h"})
        k2 = s.add_job("confirmation", 0, {"kind": "a"}, {"x": 1.0}, seed=1)
        assert k2 == k
    with RunStore(path) as s:
        assert s.job(k)["status"] == "done" and s.job(k)["result"]["responses"]["y"] == 3.0
        assert [j["key"] for j in s.stage_jobs("confirmation")] == [k]
        assert s.counts() == {"done": 1}


def test_failure_is_recorded_with_message(tmp_path):
    with RunStore(tmp_path / "r.sqlite") as s:
        k = s.add_job("rsm", 0, {"kind": "a"}, {}, seed=0)
        s.record(k, {"status": "failed", "error": "SimulationDivergedError: NaN at step 12"})
        j = s.job(k)
        assert j["status"] == "failed" and "NaN at step 12" in j["error"] and j["result"] is None


def test_bad_status_rolls_back(tmp_path):
    with RunStore(tmp_path / "r.sqlite") as s:
        k = s.add_job("rsm", 0, {"kind": "a"}, {}, seed=0)
        with pytest.raises(ValueError, match="outcome status = 'weird' is not allowed"):
            s.record(k, {"status": "weird"})
        assert s.job(k)["status"] == "pending"


def test_a_transaction_interrupted_leaves_nothing_half_written(tmp_path):
    path = tmp_path / "r.sqlite"
    with RunStore(path) as s:
        s.add_job("rsm", 0, {"kind": "a"}, {}, seed=0)
        with pytest.raises(sqlite3.IntegrityError):
            # second statement violates NOT NULL: the first must be rolled back with it
            s._tx([("INSERT INTO stages VALUES ('x', 0, '{}', 1.0)", ()),
                   ("INSERT INTO stages VALUES ('y', 1, NULL, 1.0)", ())])
        assert s.stages() == {}
