"""Robot names: one rule for every name from every source, and how the CSVs write them.

A name reaches files (``path_id`` in ``paths.csv`` and ``summary.csv``), JSON
and the terminal (warnings name the start).  Whatever its source -- a
scenario's ``robots[].name``, a start list's ``name`` column, the generated
``start1``, ``start2``, ... of ``--start``, or a :class:`~fluidplan.core.problem.Robot`
given to the API -- it passes :func:`check_name`:

* it holds a visible character and no control character: no C0/C1 control
  (NUL, CR, LF, ESC of an ANSI/OSC sequence, DEL...), no Unicode format
  character (bidirectional overrides, zero-width spaces, the byte-order
  mark), no line or paragraph separator, no lone surrogate;
* it neither begins nor ends with white space, and has at most
  :data:`MAX_NAME_LENGTH` characters.

Commas and quotes are fine: the CSV writers quote them (RFC 4180).  A name a
spreadsheet would run as a formula -- beginning with ``=``, ``+``, ``-`` or
``@`` -- is written with a leading ``'`` (OWASP's advice on CSV injection),
as is a name that itself begins with ``'``, so that :func:`name_from_csv`
reads every name back exactly.
"""

from __future__ import annotations

import unicodedata

from ..errors import InputError

__all__ = ["check_name", "csv_text", "name_from_csv", "MAX_NAME_LENGTH", "FORMULA_PREFIXES"]

MAX_NAME_LENGTH = 200
#: First characters that make a spreadsheet read a cell as a formula (OWASP), and the quote
#: that marks a neutralised one.
FORMULA_PREFIXES = ("=", "+", "-", "@")
_QUOTE = "'"
#: Unicode categories refused in a name: controls, format characters (bidi overrides,
#: zero-width characters, BOM), surrogates, line and paragraph separators.
_REFUSED = frozenset(("Cc", "Cf", "Cs", "Zl", "Zp"))


def _describe(ch: str) -> str:
    name = unicodedata.name(ch, "")
    if not name and unicodedata.category(ch) == "Cc":
        name = {0: "NUL", 9: "TAB", 10: "LINE FEED", 13: "CARRIAGE RETURN", 27: "ESCAPE",
                127: "DELETE"}.get(ord(ch), "a control character")
    return f"U+{ord(ch):04X}" + (f" {name}" if name else "")


def check_name(name, what: str = "a robot name") -> str:
    """``name`` if it keeps the rule of the module docstring; else :class:`InputError`
    (with ``value``: the caller adds the file, line or key)."""
    if not isinstance(name, str):
        raise InputError(f"{what} must be text", value=name)
    if not name.strip():
        raise InputError(f"{what} must not be empty", value=name)
    for i, ch in enumerate(name):
        if unicodedata.category(ch) in _REFUSED:
            raise InputError(f"{what} must not hold control characters ({_describe(ch)} at "
                             f"character {i + 1})", value=name)
    if name != name.strip():
        raise InputError(f"{what} must not begin or end with white space", value=name)
    if len(name) > MAX_NAME_LENGTH:
        raise InputError(f"{what} must have at most {MAX_NAME_LENGTH} characters "
                         f"(it has {len(name)})", value=name)
    return name


def csv_text(name: str) -> str:
    """``name`` as a CSV cell's text: a leading ``'`` when a spreadsheet would read it as a
    formula, or when it begins with ``'`` itself (so that reading back is exact)."""
    check_name(name)
    if name.startswith(FORMULA_PREFIXES + (_QUOTE,)):
        return _QUOTE + name
    return name


def name_from_csv(text: str) -> str:
    """The name a CSV cell written by :func:`csv_text` holds."""
    return text[1:] if text.startswith(_QUOTE) else text
