"""The run store: one SQLite file beside the project file; every job, result and failure.

A job is keyed by :func:`job_key`, a hash of (experiment, parameters, seed, demcal version),
so the same simulation asked for twice — by a resumed run, by two stages, by a second
profile of the same file — is computed once. Every write is one SQLite transaction (WAL
journal): a process killed at any moment leaves the store as it was before or after a
whole write, never in between, and loses at most the jobs that were in flight.

Tables: ``jobs`` (key, experiment, parameters, seed, version, status, result, error,
traceback, wall_s, host, times), ``stage_jobs`` (stage, index -> key: which jobs a stage
asked for, in design order) and ``stages`` (stage summaries: choices a stage made, its
fits, for the report and ``demcal status``).

>>> import tempfile, pathlib
>>> s = RunStore(pathlib.Path(tempfile.mkdtemp()) / "runs.sqlite")
>>> k = s.add_job("rsm", 0, {"kind": "x"}, {"a": 1.0}, seed=3)
>>> s.record(k, {"status": "done", "result": {"responses": {"y": 2.0}}, "wall_s": 0.1})
>>> s.job(k)["result"]["responses"]
{'y': 2.0}
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

from demcal._version import __version__
from demcal.core.io import content_hash

__all__ = ["RunStore", "job_key"]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS jobs (
    key TEXT PRIMARY KEY, experiment TEXT NOT NULL, parameters TEXT NOT NULL,
    seed INTEGER NOT NULL, version TEXT NOT NULL, status TEXT NOT NULL DEFAULT 'pending',
    result TEXT, error TEXT, traceback TEXT, wall_s REAL, host TEXT,
    created REAL NOT NULL, started REAL, finished REAL);
CREATE TABLE IF NOT EXISTS stage_jobs (
    stage TEXT NOT NULL, idx INTEGER NOT NULL, key TEXT NOT NULL REFERENCES jobs(key),
    PRIMARY KEY (stage, idx));
CREATE TABLE IF NOT EXISTS stages (
    name TEXT PRIMARY KEY, position INTEGER NOT NULL, summary TEXT NOT NULL, updated REAL NOT NULL);
"""


def job_key(experiment: dict, parameters: dict, seed: int, version: str = __version__) -> str:
    """Hex digest naming one simulation: same inputs, same key, on any machine.

    >>> job_key({"kind": "x"}, {"a": 1.0}, 0) == job_key({"kind": "x"}, {"a": 1.0}, 0)
    True
    """
    return content_hash({"experiment": experiment, "parameters": parameters, "seed": int(seed),
                         "version": version})


class RunStore:
    """SQLite run store at ``path`` (created with its folder on first use)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # isolation_level=None: transactions are explicit (BEGIN IMMEDIATE in _tx)
        self._db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        self._db.row_factory = sqlite3.Row
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.executescript(_SCHEMA)

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _tx(self, statements):
        db = self._db
        db.execute("BEGIN IMMEDIATE")
        try:
            for sql, args in statements:
                db.execute(sql, args)
            db.execute("COMMIT")
        except BaseException:
            db.execute("ROLLBACK")
            raise

    # ---- jobs ---------------------------------------------------------------------------
    def add_job(self, stage: str, idx: int, experiment: dict, parameters: dict, *, seed: int) -> str:
        """Register that ``stage`` needs this job as its run ``idx``; returns the key.

        An existing job (any stage) is reused with its status and result.
        """
        key = job_key(experiment, parameters, seed)
        self._tx([
            ("INSERT OR IGNORE INTO jobs (key, experiment, parameters, seed, version, created) "
             "VALUES (?, ?, ?, ?, ?, ?)",
             (key, json.dumps(experiment, sort_keys=True), json.dumps(parameters, sort_keys=True),
              int(seed), __version__, time.time())),
            ("INSERT OR REPLACE INTO stage_jobs (stage, idx, key) VALUES (?, ?, ?)", (stage, idx, key)),
        ])
        return key

    def mark_running(self, key: str) -> None:
        self._tx([("UPDATE jobs SET status='running', started=? WHERE key=? AND status!='done'",
                   (time.time(), key))])

    def record(self, key: str, outcome: dict) -> None:
        """Store a job's outcome from :func:`demcal.workflow.experiments.execute_job` atomically."""
        status = outcome.get("status")
        if status not in ("done", "failed"):
            raise ValueError(f"outcome status = {status!r} is not allowed: expected 'done' or 'failed'")
        self._tx([(
            "UPDATE jobs SET status=?, result=?, error=?, traceback=?, wall_s=?, host=?, finished=? "
            "WHERE key=?",
            (status, json.dumps(outcome.get("result")) if status == "done" else None,
             outcome.get("error"), outcome.get("traceback"), outcome.get("wall_s"),
             outcome.get("host"), time.time(), key))])

    def job(self, key: str) -> dict | None:
        row = self._db.execute("SELECT * FROM jobs WHERE key=?", (key,)).fetchone()
        return None if row is None else _row(row)

    def stage_jobs(self, stage: str) -> list[dict]:
        """The jobs ``stage`` asked for, in its run order (index), each with ``idx``."""
        rows = self._db.execute(
            "SELECT s.idx, j.* FROM stage_jobs s JOIN jobs j ON j.key = s.key WHERE s.stage=? "
            "ORDER BY s.idx", (stage,)).fetchall()
        return [_row(r) for r in rows]

    def jobs(self) -> list[dict]:
        return [_row(r) for r in self._db.execute("SELECT * FROM jobs ORDER BY created").fetchall()]

    def counts(self) -> dict[str, int]:
        """Number of jobs per status."""
        rows = self._db.execute("SELECT status, COUNT(*) FROM jobs GROUP BY status").fetchall()
        return {r[0]: r[1] for r in rows}

    # ---- stage summaries --------------------------------------------------------------
    def save_stage(self, name: str, position: int, summary: dict) -> None:
        self._tx([("INSERT OR REPLACE INTO stages (name, position, summary, updated) VALUES (?, ?, ?, ?)",
                   (name, position, json.dumps(summary, default=_default), time.time()))])

    def stages(self) -> dict[str, dict]:
        rows = self._db.execute("SELECT name, summary FROM stages ORDER BY position").fetchall()
        return {r[0]: json.loads(r[1]) for r in rows}


def _default(o):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"cannot store {type(o).__name__} as JSON")


def _row(row: sqlite3.Row) -> dict:
    d = dict(row)
    for k in ("experiment", "parameters", "result"):
        if d.get(k) is not None:
            d[k] = json.loads(d[k])
    return d
