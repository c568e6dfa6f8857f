"""Progress of a calibration with rich: runs done / total and time left, one bar per stage.

Each finished run is also printed as one line (stage, run, response or error), so a log
of a non-interactive run (``make run``, a cluster job) says what happened without a terminal.

>>> from rich.console import Console
>>> p = RichProgress(Console(file=open("/dev/null", "w")))
>>> t = p.start("response_surface", 3, 1); p.finish(t)
"""

from __future__ import annotations

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

__all__ = ["RichProgress"]


class RichProgress:
    """Progress display on ``console`` (stderr by default)."""

    def __init__(self, console: Console | None = None, *, responses: list[str] | None = None,
                 units: dict[str, str] | None = None):
        self.console = console or Console(stderr=True)
        self.responses = responses or []
        self.units = units or {}  # response -> unit shown after its value ("deg", "%")
        self._progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                                  MofNCompleteColumn(), TextColumn("runs"), TimeElapsedColumn(),
                                  TextColumn("left"), TimeRemainingColumn(), console=self.console,
                                  transient=False)
        self._started = False

    def start(self, stage: str, total: int, done: int):
        if not self._started:
            self._progress.start()
            self._started = True
        if done:
            self._progress.console.print(f"{stage}: {done} of {total} runs already in the store")
        return self._progress.add_task(stage, total=total, completed=done)

    def advance(self, task, stage: str, job: dict, outcome: dict) -> None:
        self._progress.advance(task)
        wall = outcome.get("wall_s") or 0.0
        if outcome.get("status") == "done":
            resp = (outcome.get("result") or {}).get("responses", {})
            # the calibration's responses where the run has them; a run of another kind (a
            # validation meter) shows its own instead of "angle=None"
            shown = {k: resp[k] for k in self.responses if k in resp} or resp
            text = ", ".join(self._value(k, v) for k, v in shown.items())
            flags = (outcome.get("result") or {}).get("flags") or []
            self._progress.console.print(f"  {stage} seed {job['seed']}: {text} ({wall:.1f} s)"
                                         + (f" [yellow]{len(flags)} flag(s)[/]" if flags else ""))
        else:
            self._progress.console.print(f"  {stage} seed {job['seed']}: [red]failed[/] "
                                         f"{outcome.get('error', '')[:200]}")

    def _value(self, name: str, value) -> str:
        """``name=value unit``; a percentage is written ``87.5 %``, a dimensionless value bare."""
        num = f"{value:.4g}" if isinstance(value, float) else f"{value}"
        unit = self.units.get(name, "")
        return f"{name}={num} {unit}" if unit and value is not None else f"{name}={num}"

    def finish(self, task) -> None:
        self._progress.refresh()

    def stop(self) -> None:
        if self._started:
            self._progress.stop()
            self._started = False
