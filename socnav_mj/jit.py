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
kernels as plain Python, for debugging (episodes may then differ in the last bits, above).
"""

from __future__ import annotations

import functools
import types
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])


def kernel(func: F) -> F:
    """``func`` compiled by ``numba.njit(cache=True)`` when first called.

    A kernel may call another kernel of its own module: numba sees the callee's compiled
    form. (Keep callees in the caller's module: numba's disk cache checks only the
    caller's source file, so a callee edited elsewhere would leave a stale caller.)"""
    compiled: Callable[..., Any] | None = None

    def dispatcher() -> Callable[..., Any]:
        nonlocal compiled
        if compiled is None:
            compiled = _compile(func)
        return compiled

    @functools.wraps(func)
    def call(*args: Any) -> Any:
        return (compiled or dispatcher())(*args)

    call.dispatcher = dispatcher  # type: ignore[attr-defined]
    return call  # type: ignore[return-value]


def _compile(func: Callable[..., Any]) -> Callable[..., Any]:
    """numba's compiled ``func``; the kernels it calls are bound to their compiled forms
    (a copy of the function over a copy of its globals: the module keeps the wrappers)."""
    import numba

    callees = {}
    for name in func.__code__.co_names:
        dispatcher = getattr(func.__globals__.get(name), "dispatcher", None)
        if callable(dispatcher):
            callees[name] = dispatcher()
    if callees:
        bound = types.FunctionType(
            func.__code__, {**func.__globals__, **callees}, func.__name__, func.__defaults__
        )
        bound.__qualname__, bound.__doc__ = func.__qualname__, func.__doc__
        func = bound
    try:
        return numba.njit(cache=True)(func)
    except RuntimeError:  # no writable cache directory anywhere: compile in memory
        return numba.njit(func)
