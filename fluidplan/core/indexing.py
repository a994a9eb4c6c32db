"""The one rule for the integer type of index arrays."""

from __future__ import annotations

import numpy as np

__all__ = ["index_dtype"]


def index_dtype(*sizes: int):
    """``int32`` when every index or count of the given sizes fits in it, else ``int64``.

    Half the memory and bandwidth of int64 for every graph up to two billion nodes.
    """
    return np.int32 if max(sizes, default=0) < 2**31 - 1 else np.int64
