"""Command line (typer). Each command group lives in its own module and is registered in main."""
