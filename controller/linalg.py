"""``solve``: the LAPACK call of ``np.linalg.solve``, bit for bit, without its Python checks.

``np.linalg.solve`` spends more of its time on argument checks and an ``np.errstate``
context than in LAPACK's ``gesv`` for the 6 x 6 to 12 x 12 systems of a control step
(about 5.5 us a call, of which the ``gesv`` ufunc takes 2.2 on this project's CI machine);
the step solves three. NumPy's ``_umath_linalg`` is private, so without it this falls back
to ``np.linalg.solve``.
"""

from __future__ import annotations

import numpy as np

try:
    from numpy.linalg import _umath_linalg
except ImportError:  # pragma: no cover - a NumPy without the module: the public function
    _umath_linalg = None


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``x`` with ``a x = b`` for a float64 square ``a`` and ``b`` of shape (n,) or (n, k):
    the values of ``np.linalg.solve(a, b)``. A singular ``a`` gives NaN (with NumPy's
    "invalid value" warning) where ``np.linalg.solve`` raises ``LinAlgError``; NumPy's
    floating-point error state applies as to any ufunc."""
    if _umath_linalg is None:  # pragma: no cover
        return np.linalg.solve(a, b)
    gesv = _umath_linalg.solve1 if b.ndim == 1 else _umath_linalg.solve
    return gesv(a, b)  # float64 in: the "dd->d" loop, as np.linalg.solve's signature picks
