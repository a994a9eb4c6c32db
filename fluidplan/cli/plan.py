"""``fluidplan plan``."""

import click


@click.command("plan")
def command():
    """(not yet)"""
    raise click.UsageError("not built yet")
