"""``fluidplan check``."""

import click


@click.command("check")
def command():
    """(not yet)"""
    raise click.UsageError("not built yet")
