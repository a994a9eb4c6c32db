"""Allocating large temporaries without transparent huge pages (numpy's private switch).

numpy asks the kernel for transparent huge pages (``madvise(MADV_HUGEPAGE)``) on
every large array.  Where the kernel compacts memory synchronously on such a fault
(``/sys/kernel/mm/transparent_hugepage/defrag = madvise``), a step that allocates
and first writes many large arrays -- the multigrid setup, the route graph -- runs
markedly slower in a fresh process (docs/multigrid.md, "Setup and huge pages").
Pages only change speed, never a result.  The switch is probed once at import; if
numpy does not have it, :func:`without_huge_pages` does nothing.
"""

from __future__ import annotations

import contextlib

__all__ = ["without_huge_pages"]


def _huge_page_switch():
    """numpy's private switch for ``madvise(MADV_HUGEPAGE)`` on large arrays, or ``None``."""
    try:
        from numpy._core import multiarray
    except ImportError:  # pragma: no cover - numpy < 2
        from numpy.core import multiarray
    get = getattr(multiarray, "_get_madvise_hugepage", None)
    put = getattr(multiarray, "_set_madvise_hugepage", None)
    return (get, put) if get is not None and put is not None else None


_HUGE_PAGES = _huge_page_switch()


@contextlib.contextmanager
def without_huge_pages():
    """Allocate without asking for transparent huge pages, then restore numpy's setting."""
    switch = _HUGE_PAGES
    previous = switch[0]() if switch is not None else None
    if switch is not None:
        switch[1](False)
    try:
        yield
    finally:
        if previous is not None:
            switch[1](previous)
