"""The ``demcal`` command: entry point and registration of the command groups."""

from __future__ import annotations

import typer

from demcal._version import __version__

app = typer.Typer(
    name="demcal",
    help="Calibrate DEM parameters of granular materials: measure, simulate, design, analyse.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"demcal {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version_callback, is_eager=True, help="Show the version and exit."
    ),
) -> None:
    """demcal command line."""


def _register() -> None:
    # Each group module defines ``register(app)``; import lazily-cheap modules only.
    from demcal.cli import sim_cmds

    sim_cmds.register(app)
    for name in ("doe_cmds", "measure_cmds", "workflow_cmds"):
        try:
            mod = __import__(f"demcal.cli.{name}", fromlist=["register"])
        except ModuleNotFoundError as exc:  # group not built yet in this checkout
            if exc.name != f"demcal.cli.{name}":
                raise
            continue
        mod.register(app)


_register()


def main() -> None:
    """Run the command line."""
    app()
