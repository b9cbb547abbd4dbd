"""Command-line interface of dmgplan (typer). The library lives in :mod:`dmgplan`."""
