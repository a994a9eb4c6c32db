"""``fluidplan render``."""

import click


@click.command("render")
def command():
    """(not yet)"""
    raise click.UsageError("not built yet")
