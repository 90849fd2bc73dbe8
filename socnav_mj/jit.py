"""Compiled kernels for the per-step hot spots: numba, compiled on first call.

Why: a control step of a few agents pays numpy ~1-2 us per call on tiny arrays, more than
the arithmetic itself; a loop compiled by numba does the same operations in one call
(issue 17). A kernel keeps the numpy form's floats bit for bit: numba's default (no
fastmath) neither reassociates sums nor fuses multiply-adds, and kernels use only
correctly rounded operations (+ - * / sqrt) and the C library's ``hypot``, ``exp``, ``cos``
and ``sin``, which numpy calls too (numpy's float64 ``exp`` has its own loop only on
AVX-512 CPUs), as does Python's ``math`` except for ``hypot``: CPython computes its own,
which can differ in the last bit, so code that must match a kernel uses numpy's. A
kernel given a ``numpy.random.Generator`` draws from it (numba's ``random()`` is NumPy's,
on the same bit generator state).
tests/test_fast_paths.py holds each kernel to the numpy form it replaces, and
tests/test_physics.py the divergence check to every warning and non-finite value.

Compiled code is cached on disk (numba's ``cache=True``: beside the module, else in the
user's cache directory, else nowhere). numba is imported on the first call, so ``import
socnav_mj`` and the CLIs' argument checks stay quick. ``NUMBA_DISABLE_JIT=1`` runs the
kernels as plain Python, for debugging.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])


def kernel(func: F) -> F:
    """``func`` compiled by ``numba.njit(cache=True)`` when first called."""
    compiled: Callable[..., Any] | None = None

    @functools.wraps(func)
    def call(*args: Any) -> Any:
        nonlocal compiled
        if compiled is None:
            import numba

            try:
                compiled = numba.njit(cache=True)(func)
            except RuntimeError:  # no writable cache directory anywhere: compile in memory
                compiled = numba.njit(func)
        return compiled(*args)

    return call  # type: ignore[return-value]
