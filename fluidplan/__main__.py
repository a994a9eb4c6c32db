"""``python -m fluidplan``: the same as the ``fluidplan`` command."""

from .cli.main import main

if __name__ == "__main__":
    main()
