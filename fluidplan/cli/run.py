"""``fluidplan run``."""

import click


@click.command("run")
def command():
    """(not yet)"""
    raise click.UsageError("not built yet")
