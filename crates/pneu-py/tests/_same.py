"""The one structural comparison of the parity tests: CLI JSON against the
Python results, Dask against in-process, bit for bit."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

import pneu


def assert_same(a: Any, b: Any, path: str = "doc") -> None:
    """Equal structures; floats equal exactly (or both NaN); arrays equal
    element by element; DiarcConfig by its fields."""
    if isinstance(a, dict):
        assert isinstance(b, dict), path
        assert sorted(a) == sorted(b), f"{path}: keys {sorted(a)} != {sorted(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=path)
    elif isinstance(a, pneu.DiarcConfig):
        assert a.to_dict() == b.to_dict(), path
    elif isinstance(a, float) or isinstance(b, float):
        assert a is not None and b is not None, f"{path}: {a!r} != {b!r}"
        fa, fb = float(a), float(b)
        assert fa == fb or (math.isnan(fa) and math.isnan(fb)), f"{path}: {a!r} != {b!r}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"
