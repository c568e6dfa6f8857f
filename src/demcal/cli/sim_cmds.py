"""Simulation commands: ``demcal example``."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    """Add the simulation commands to ``app``."""

    @app.command("example")
    def example(
        name: str = typer.Argument("rapeseed-pile", help="Bundled example to run."),
        output: str = typer.Option("examples/rapeseed_pile/output", help="Output folder."),
    ) -> None:
        """Run a bundled example."""
        from demcal.examples_runner import run_example

        run_example(name, output)
