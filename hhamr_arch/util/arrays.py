"""Array type aliases and the read-only view helper shared by every package.

Our choice: one spelling of the dtype aliases so that a signature reads the same everywhere;
the aliases are plain ``numpy.typing.NDArray`` specialisations (no runtime cost).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["BoolArray", "FloatArray", "IntArray", "read_only", "read_only_view"]

FloatArray = NDArray[np.float64]
"""An array of 64-bit floats."""
BoolArray = NDArray[np.bool_]
"""An array of booleans."""
IntArray = NDArray[np.int64]
"""An array of 64-bit integers."""


def read_only(a: NDArray[Any]) -> NDArray[Any]:
    """Return ``a`` as a C-contiguous array that refuses writes.

    Our choice, for static data built once (maps, kernel parameters): an array that is already
    C-contiguous is frozen in place (no copy), any other is copied first.
    """
    out = np.ascontiguousarray(a)
    out.setflags(write=False)
    return out


def read_only_view(a: NDArray[Any]) -> NDArray[Any]:
    """Return a view of ``a`` that refuses writes; ``a`` itself stays writable (live state)."""
    v = a.view()
    v.flags.writeable = False
    return v
