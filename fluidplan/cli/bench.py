"""``fluidplan bench``."""

import click


@click.command("bench")
def command():
    """(not yet)"""
    raise click.UsageError("not built yet")
