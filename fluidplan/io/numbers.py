"""Numbers as text: the one strict reader of decimal numbers in CSVs and on the command line.

Python's ``float()`` reads more than a CSV writer or a person means by a
number: ``"3_0"`` is 30, ``"١٢"`` (Arabic-Indic digits) and ``"１２"`` (full
width) are 12, and surrounding Unicode spaces vanish.  Every reader of
fluidplan parses numbers with :func:`parse_number` instead, so ``x,y`` in a
start list, ``col,row`` in a paths file, ``--start`` and ``--max-memory`` all
agree on what a number is.
"""

from __future__ import annotations

import re

__all__ = ["parse_number", "parse_integer", "NUMBER_FORM"]

#: A decimal number in ASCII: optional sign, digits with an optional fraction, an optional
#: exponent.  ``inf``, ``infinity`` and ``nan`` are read too, so that a caller can say the
#: value must be finite rather than that it is not a number.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
                     r"|[+-]?(?:inf|infinity|nan)", re.ASCII | re.IGNORECASE)
_INTEGER = re.compile(r"[+-]?[0-9]+", re.ASCII)
_BLANK = " \t"
NUMBER_FORM = "a decimal number such as 12, -3.5 or 1e-3"


def parse_number(text: str) -> float:
    """``text`` (spaces and tabs around it allowed) as a float; ``ValueError`` if it is not
    a decimal number in ASCII digits.  ``1e400`` reads as ``inf``: callers check range."""
    t = text.strip(_BLANK)
    if not _NUMBER.fullmatch(t):
        raise ValueError(f"not a number: {text!r}")
    return float(t)


def parse_integer(text: str) -> int:
    """``text`` as an int in ASCII digits; ``ValueError`` otherwise."""
    t = text.strip(_BLANK)
    if not _INTEGER.fullmatch(t):
        raise ValueError(f"not an integer: {text!r}")
    return int(t)
