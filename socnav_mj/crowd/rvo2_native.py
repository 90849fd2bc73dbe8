"""RVO2's solves from compiled code: the C++ calls ``rvo2.PyRVOSimulator`` makes, without
Python's four calls per agent (issue 17).

A solve sets every agent's position, velocity and preferred velocity, runs ``doStep`` and
reads the new velocities back. Through the Cython wrapper that is 4 Python calls an agent
(~1 us each with the tuples: ~30 us for 20 humans, as much as RVO2's own ``doStep``); here
one compiled call does every world's solves. The wrapper casts each Python float to RVO2's
C ``float`` and each result back exactly; the kernel makes the same casts, so the
velocities are the same bits (tests/test_orca.py holds the two paths to each other).

The kernel calls the extension's exported C++ functions (``RVO::RVOSimulator`` members,
Itanium C++ ABI: Linux and macOS) on the simulator pointer the wrapper keeps right after
the Python object header (``cdef RVOSimulator *thisptr``, its only field). ``available()``
checks both, then solves a small crowd both ways and compares the bits; where anything
differs (another rvo2 build or platform), with ``NUMBA_DISABLE_JIT=1`` or with
``SOCNAV_RVO2_NATIVE=0``, it is False and ``socnav_mj.crowd.orca`` keeps the Python calls.
"""

from __future__ import annotations

import ctypes
import functools
import os
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import rvo2

from socnav_mj.jit import kernel

_SYMBOLS = {
    "set_position": "_ZN3RVO12RVOSimulator16setAgentPositionEmRKNS_7Vector2E",
    "set_velocity": "_ZN3RVO12RVOSimulator16setAgentVelocityEmRKNS_7Vector2E",
    "set_pref_velocity": "_ZN3RVO12RVOSimulator20setAgentPrefVelocityEmRKNS_7Vector2E",
    "do_step": "_ZN3RVO12RVOSimulator6doStepEv",
    "get_velocity": "_ZNK3RVO12RVOSimulator16getAgentVelocityEm",
    "num_agents": "_ZNK3RVO12RVOSimulator12getNumAgentsEv",
}

# the Python object header, then ``cdef RVOSimulator *thisptr``
_WRAPPER_SIZE = object.__basicsize__ + ctypes.sizeof(ctypes.c_void_p)


class EntryPoints(NamedTuple):
    """Addresses of the RVO2 member functions the kernel calls."""

    set_position: int
    set_velocity: int
    set_pref_velocity: int
    do_step: int
    get_velocity: int
    num_agents: int


def _entry_points() -> tuple[EntryPoints | None, str]:
    """The functions' addresses, or None and why not."""
    if os.environ.get("SOCNAV_RVO2_NATIVE", "1") == "0":
        return None, "SOCNAV_RVO2_NATIVE=0"
    if rvo2.PyRVOSimulator.__basicsize__ != _WRAPPER_SIZE:
        return None, "rvo2.PyRVOSimulator holds more than the simulator pointer"
    try:
        lib = ctypes.CDLL(rvo2.__file__)
        found = {
            k: ctypes.cast(getattr(lib, s), ctypes.c_void_p).value for k, s in _SYMBOLS.items()
        }
    except (OSError, AttributeError) as err:
        return None, f"rvo2's C++ functions are not reachable ({err})"
    return EntryPoints(**found), ""  # type: ignore[arg-type]


def address(sim: rvo2.PyRVOSimulator) -> int:
    """The C++ ``RVOSimulator*`` of a wrapper object (valid while ``sim`` lives); 0 where
    the wrapper is not laid out as expected."""
    if type(sim).__basicsize__ != _WRAPPER_SIZE:
        return 0
    return ctypes.c_void_p.from_address(id(sim) + object.__basicsize__).value or 0


def _intrinsics() -> dict[str, Callable[..., Any]]:
    """numba intrinsics calling a C function at a runtime address (numba cannot cache a
    kernel holding ctypes function objects; an address passed in keeps it cacheable)."""
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    i8p, i64 = ir.IntType(8).as_pointer(), ir.IntType(64)

    def call(builder: Any, fn: Any, ret: Any, args: list[Any], kinds: list[Any]) -> Any:
        fnty = ir.FunctionType(ret, kinds)
        casted = [
            builder.inttoptr(a, k) if k == i8p else a for a, k in zip(args, kinds, strict=True)
        ]
        return builder.call(builder.inttoptr(fn, fnty.as_pointer()), casted)

    @intrinsic
    def set_vector(typingctx, fn, sim, i, xy):  # type: ignore[no-untyped-def]
        """``void fn(RVOSimulator*, size_t, const Vector2&)``; xy: address of 2 floats."""

        def codegen(context, builder, sig, args):  # type: ignore[no-untyped-def]
            call(builder, args[0], ir.VoidType(), list(args[1:]), [i8p, i64, i8p])
            return context.get_dummy_value()

        return types.void(types.uint64, types.uint64, types.uint64, types.uint64), codegen

    @intrinsic
    def call_void(typingctx, fn, sim):  # type: ignore[no-untyped-def]
        """``void fn(RVOSimulator*)``."""

        def codegen(context, builder, sig, args):  # type: ignore[no-untyped-def]
            call(builder, args[0], ir.VoidType(), [args[1]], [i8p])
            return context.get_dummy_value()

        return types.void(types.uint64, types.uint64), codegen

    @intrinsic
    def call_size(typingctx, fn, sim):  # type: ignore[no-untyped-def]
        """``size_t fn(const RVOSimulator*)``."""

        def codegen(context, builder, sig, args):  # type: ignore[no-untyped-def]
            return call(builder, args[0], i64, [args[1]], [i8p])

        return types.uint64(types.uint64, types.uint64), codegen

    @intrinsic
    def get_vector(typingctx, fn, sim, i):  # type: ignore[no-untyped-def]
        """``const Vector2& fn(const RVOSimulator*, size_t)`` as a float pointer."""

        def codegen(context, builder, sig, args):  # type: ignore[no-untyped-def]
            ptr = call(builder, args[0], i8p, list(args[1:]), [i8p, i64])
            return builder.bitcast(ptr, ir.FloatType().as_pointer())

        return types.CPointer(types.float32)(types.uint64, types.uint64, types.uint64), codegen

    return {
        "set_vector": set_vector,
        "call_void": call_void,
        "call_size": call_size,
        "get_vector": get_vector,
    }


def _install_intrinsics() -> None:
    """Put the intrinsics where ``_solve_blocks`` looks them up, before it compiles."""
    if "set_vector" not in globals():
        globals().update(_intrinsics())


@kernel
def _solve_blocks(
    fns: np.ndarray,
    sims: np.ndarray,
    starts: np.ndarray,
    stepping: np.ndarray,
    rows: np.ndarray,
    out: np.ndarray,
) -> bool:
    """Block j (rows[starts[j]:starts[j + 1]], (px, py, vx, vy, ux, uy) each) solved by the
    simulator at sims[j] into the same rows of ``out`` (K, 2); zeros where not
    stepping[j]. ``fns``: the EntryPoints. False (nothing solved further) where a block's
    size is not its simulator's number of agents."""
    buf = np.empty(2, np.float32)
    xy = buf.ctypes.data
    set_p, set_v, set_u, step, get_v, count = fns[0], fns[1], fns[2], fns[3], fns[4], fns[5]
    for j in range(len(sims)):
        s, e = starts[j], starts[j + 1]
        if not stepping[j]:
            out[s:e] = 0.0
            continue
        sim = sims[j]
        if call_size(count, sim) != e - s:  # noqa: F821 (installed by _install_intrinsics)
            return False
        for i in range(e - s):
            r = rows[s + i]
            buf[0], buf[1] = np.float32(r[0]), np.float32(r[1])
            set_vector(set_p, sim, i, xy)  # noqa: F821
            buf[0], buf[1] = np.float32(r[2]), np.float32(r[3])
            set_vector(set_v, sim, i, xy)  # noqa: F821
            buf[0], buf[1] = np.float32(r[4]), np.float32(r[5])
            set_vector(set_u, sim, i, xy)  # noqa: F821
        call_void(step, sim)  # noqa: F821
        for i in range(e - s):
            v = get_vector(get_v, sim, i)  # noqa: F821
            out[s + i, 0], out[s + i, 1] = v[0], v[1]
    return True


def solve_blocks(
    sims: np.ndarray, starts: np.ndarray, stepping: np.ndarray, rows: np.ndarray
) -> np.ndarray:
    """New velocities (K, 2) of rows (K, 6) in blocks, block j by the simulator at
    ``sims[j]`` (``address``; uint64): see ``_solve_blocks``. Needs ``available()``."""
    fns = _native()[0]
    assert fns is not None, "rvo2_native.solve_blocks called where available() is False"
    out = np.empty((len(rows), 2))
    if not _solve_blocks(fns, sims, starts, stepping, rows, out):
        raise ValueError("ORCA rows do not match the simulators' agents")
    return out


@functools.cache
def _native() -> tuple[np.ndarray | None, str]:
    """The entry points as the kernel takes them, once checked against the Python calls."""
    entry, why = _entry_points()
    if entry is None:
        return None, why
    from numba.core import config

    if config.DISABLE_JIT:
        return None, "NUMBA_DISABLE_JIT=1 (the kernel calls C through numba intrinsics)"
    _install_intrinsics()
    fns = np.array(entry, dtype=np.uint64)
    rng = np.random.default_rng(7)
    sims, blocks = [], []
    for k in (4, 3):  # two crowds of neighbours, some converging (ORCA lines active)
        sim = rvo2.PyRVOSimulator(0.25, 10.0, 10, 5.0, 5.0, 0.3, 1.0)
        for _ in range(k):
            sim.addAgent((0.0, 0.0))
        sims.append(sim)
        blocks.append(np.hstack([rng.uniform(-1.5, 1.5, (k, 2)), rng.uniform(-1, 1, (k, 4))]))
    rows = np.vstack(blocks)
    expected = []
    for sim, block in zip(sims, blocks, strict=True):
        for i, (px, py, vx, vy, ux, uy) in enumerate(block.tolist()):
            sim.setAgentPosition(i, (px, py))
            sim.setAgentVelocity(i, (vx, vy))
            sim.setAgentPrefVelocity(i, (ux, uy))
        sim.doStep()
        expected += [sim.getAgentVelocity(i) for i in range(len(block))]
    out = np.full((len(rows), 2), np.nan)
    ok = _solve_blocks(
        fns,
        np.array([address(s) for s in sims], dtype=np.uint64),
        np.array([0, 4, 7], dtype=np.int64),
        np.ones(2, dtype=bool),
        rows,
        out,
    )
    if not (ok and np.array_equal(out, np.array(expected))):
        return None, "the compiled solve differs from rvo2's Python calls"
    return fns, ""


def available() -> bool:
    """Whether ``solve_blocks`` can be used (checked once per process)."""
    return _native()[0] is not None


def unavailable_reason() -> str:
    """Why ``available()`` is False ("" where it is True)."""
    return _native()[1]
