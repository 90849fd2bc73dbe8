"""A control step's physics substeps in one compiled call (issue 17).

A control step runs ``mj_step`` once per physics sample (10 in open scenes) and after each
one copies the agents' positions and gathers the contacts. From Python each sample costs a
binding call, an array copy and a look at ``ncon`` and the contact arena (~1 us a sample:
single env steps 1.05-1.12x faster with this module, bench/bench_native_steps.py); here
one numba call (socnav_mj.jit) runs them all:
MuJoCo's own ``mj_step`` (the C function the binding wraps, from the library it loaded),
the same floats.

The kernel needs three facts about this MuJoCo build that the bindings do not expose as
arrays: where ``mjData`` keeps ``ncon`` and the ``contact`` pointer (the arena's start),
and ``mjContact``'s size and the offset of ``geom`` in it. ``_layout``
learns them from a small model with known contacts and checks them; ``_native`` then steps
that model both ways and compares every float. Where anything fails (another build or
platform), with ``NUMBA_DISABLE_JIT=1`` or ``SOCNAV_MUJOCO_NATIVE=0``, ``available()`` is
False and socnav_mj.sim keeps its Python loop.

The binding turns a MuJoCo error inside ``mj_step`` into a Python exception; called from
here, MuJoCo's default handler would end the process. Its only error a step can reach
for these models is running out of arena, so ``NativeSteps.run`` declines (the caller
steps in Python) once MuJoCo has used more than half of the arena.
"""

from __future__ import annotations

import ctypes
import functools
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import mujoco
import numpy as np

from socnav_mj.jit import kernel

ARENA_HEADROOM = 0.5
"""``run`` steps natively only while MuJoCo's peak arena use is below this share."""

_SCAN = 4096  # bytes of mjData searched for ncon and the contact pointer, after solver_fwdinv


class Layout(NamedTuple):
    """Where this MuJoCo build keeps what the kernel reads."""

    mj_step: int  # address of the C function mj_step(const mjModel*, mjData*)
    ncon: int  # byte offset of ``int ncon`` in mjData
    arena: int  # byte offset of ``mjContact* contact`` in mjData (the arena's start)
    contact_size: int  # sizeof(mjContact)
    geom: int  # byte offset of ``int geom[2]`` in mjContact (``dist`` is at 0)


def _library_step() -> tuple[int | None, str]:
    """The address of ``mj_step`` in the MuJoCo library the bindings loaded."""
    here = Path(mujoco.__file__).parent
    found = sorted(here.glob("libmujoco.so*")) + sorted(here.glob("libmujoco*.dylib"))
    if not found:
        return None, f"no MuJoCo library next to {here}"
    try:
        lib = ctypes.CDLL(str(found[0]))  # already loaded: the same code and globals
        return ctypes.cast(lib.mj_step, ctypes.c_void_p).value, ""
    except (OSError, AttributeError) as err:
        return None, f"mj_step is not reachable in {found[0].name} ({err})"


_PROBE = """<mujoco><option gravity="0 0 0"/><worldbody>{}</worldbody></mujoco>"""


def _probe(n_touching: int) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """A model of spheres in a row, the first ``n_touching`` + 1 overlapping their
    neighbours (n_touching contacts, condim 3: four constraint rows each), after
    ``mj_forward``."""
    bodies = "".join(
        f'<body pos="{0.9 * i if i <= n_touching else 3.0 * i} 0 0"><freejoint/>'
        '<geom type="sphere" size="0.5"/></body>'
        for i in range(8)
    )
    model = mujoco.MjModel.from_xml_string(_PROBE.format(bodies))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _struct_words(data: mujoco.MjData, start: int, dtype: Any) -> np.ndarray:
    raw = (ctypes.c_char * _SCAN).from_address(data._address + start)
    return np.frombuffer(bytes(raw), dtype=dtype)


def _layout() -> tuple[Layout | None, str]:
    """This build's layout, learnt from probes with 0 to 5 contacts."""
    step, why = _library_step()
    if step is None:
        return None, why
    probes = [_probe(k) for k in (0, 1, 3, 5)]
    if [d.ncon for _, d in probes] != [0, 1, 3, 5] or probes[2][1].nefc != 12:
        return None, "the probe model's contacts are not the expected ones"
    data = probes[3][1]
    start = data.solver_fwdinv.ctypes.data - data._address + data.solver_fwdinv.nbytes
    if start % 8:
        return None, "mjData's layout is not the expected one"
    counts = [_struct_words(d, start, np.int32) for _, d in probes]
    ncon = [
        4 * i
        for i in range(len(counts[0]))
        if all(c[i] == d.ncon for c, (_, d) in zip(counts, probes, strict=True))
    ]
    # the contact pointer (d->contact = d->arena) of each probe with contacts, where the
    # wrapper's dist points; the same offset in three MjData, so no stray match
    arena = None
    for _, d in probes[1:]:
        words = _struct_words(d, start, np.uint64)
        found = set((8 * np.flatnonzero(words == d.contact.dist.ctypes.data)).tolist())
        arena = found if arena is None else arena & found
    contact = data.contact
    size = contact.dist.strides[0]
    geom = contact.geom.ctypes.data - contact.dist.ctypes.data
    if len(ncon) != 1 or not arena or not 0 < geom <= size - 8:
        return None, "mjData's ncon and contact pointer were not found where expected"
    # the arena pointer, then the contact pointer (the same address): the latter
    return Layout(step, int(start + ncon[0]), int(start + max(arena)), int(size), int(geom)), ""


def _intrinsics() -> dict[str, Callable[..., Any]]:
    """numba intrinsics: call ``void fn(void*, void*)`` at a runtime address; load an
    int32 through an address (kept as integers, so the kernel stays cacheable)."""
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    i8p = ir.IntType(8).as_pointer()

    @intrinsic
    def call_step(typingctx, fn, model, data):  # type: ignore[no-untyped-def]
        """``void fn(const mjModel*, mjData*)``."""

        def codegen(context, builder, sig, args):  # type: ignore[no-untyped-def]
            fnty = ir.FunctionType(ir.VoidType(), [i8p, i8p])
            target = builder.inttoptr(args[0], fnty.as_pointer())
            builder.call(target, [builder.inttoptr(a, i8p) for a in args[1:]])
            return context.get_dummy_value()

        return types.void(types.uint64, types.uint64, types.uint64), codegen

    @intrinsic
    def load_int(typingctx, address):  # type: ignore[no-untyped-def]
        """The int32 at ``address``."""

        def codegen(context, builder, sig, args):  # type: ignore[no-untyped-def]
            ptr = builder.inttoptr(args[0], ir.IntType(32).as_pointer())
            return builder.load(ptr)

        return types.int32(types.uint64), codegen

    return {"call_step": call_step, "load_int": load_int}


def _install_intrinsics() -> None:
    """Put the intrinsics where ``_substeps`` looks them up, before it compiles."""
    if "call_step" not in globals():
        globals().update(_intrinsics())


@kernel
def _substeps(
    mj_step: int,
    model: int,
    data: int,
    ncon_address: int,
    stride: int,
    first: int,
    n_samples: int,
    qpos: np.ndarray,
    trace: np.ndarray,
    dist: np.ndarray,
    geom: np.ndarray,
    geoms_out: np.ndarray,
    touching_out: np.ndarray,
    count: int,
) -> tuple[int, int]:
    """Samples ``first .. n_samples - 1``: ``stride`` mj_step calls each, then
    ``trace[k + 1] = qpos`` and the sample's contacts (geom pairs, dist < 0) appended to
    the outputs from row ``count``. Returns (samples done, contact count); fewer samples
    than asked where the next sample's contacts would not fit (they are still in the
    arena, not yet appended)."""
    for k in range(first, n_samples):
        for _ in range(stride):
            call_step(mj_step, model, data)  # noqa: F821 (installed by _install_intrinsics)
        trace[k + 1] = qpos
        ncon = load_int(ncon_address)  # noqa: F821
        if count + ncon > len(touching_out):
            return k, count
        for c in range(ncon):
            geoms_out[count + c, 0] = geom[c, 0]
            geoms_out[count + c, 1] = geom[c, 1]
            touching_out[count + c] = dist[c] < 0.0
        count += ncon
    return n_samples, count


class NativeSteps:
    """One world's (or vector world's) substeps through ``_substeps``: positions into a
    trace, contacts into growing (M, 2) geom pair and (M,) touching buffers."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, layout: Layout) -> None:
        self._model, self._data = model, data  # the addresses are theirs: keep them alive
        self._layout = layout
        self._addresses = (model._address, data._address, data._address + layout.ncon)
        arena = ctypes.c_void_p.from_address(data._address + layout.arena).value
        ncon = ctypes.c_int32.from_address(self._addresses[2]).value
        wrapper = data.contact.dist.ctypes.data if data.ncon else arena
        if not arena or ncon != data.ncon or arena != wrapper:
            raise RuntimeError("native_steps: this MjData is not laid out as probed")
        capacity = data.narena // layout.contact_size
        memory = (ctypes.c_char * (capacity * layout.contact_size)).from_address(arena)
        size = layout.contact_size
        self._dist = np.ndarray((capacity,), np.float64, memory, 0, (size,))
        self._geom = np.ndarray((capacity, 2), np.int32, memory, layout.geom, (size, 4))
        self.geoms = np.empty((64, 2), dtype=np.int32)
        self.touching = np.empty(64, dtype=np.bool_)

    def __getstate__(self) -> dict:
        """A copy (deepcopy, pickle) binds anew to its own model and data."""
        return {"model": self._model, "data": self._data, "layout": self._layout}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["model"], state["data"], state["layout"])

    def usable(self) -> bool:
        """Whether MuJoCo has kept within ``ARENA_HEADROOM`` of its arena so far."""
        return self._data.maxuse_arena < ARENA_HEADROOM * self._data.narena

    def run(self, stride: int, n_samples: int, qpos: np.ndarray, trace: np.ndarray) -> int:
        """Steps ``n_samples`` samples of ``stride`` physics steps; ``trace`` rows 1.. get
        ``qpos`` after each. Returns the number of contacts now in ``geoms`` and
        ``touching``."""
        mj_step = self._layout.mj_step
        model, data, ncon_address = self._addresses
        done, count = 0, 0
        while True:
            done, count = _substeps(
                mj_step, model, data, ncon_address, stride, done, n_samples, qpos, trace,
                self._dist, self._geom, self.geoms, self.touching, count,
            )  # fmt: skip
            if done == n_samples:
                return count
            grow = max(2 * len(self.touching), count + self._data.ncon)  # rare: many contacts
            self.geoms = np.resize(self.geoms, (grow, 2))
            self.touching = np.resize(self.touching, grow)
            ncon = self._data.ncon
            self.geoms[count : count + ncon] = self._geom[:ncon]
            self.touching[count : count + ncon] = self._dist[:ncon] < 0.0
            count, done = count + ncon, done + 1


@functools.cache
def _native() -> tuple[Layout | None, str]:
    """The layout, once a probe model stepped natively matched the binding's steps."""
    if os.environ.get("SOCNAV_MUJOCO_NATIVE", "1") == "0":
        return None, "SOCNAV_MUJOCO_NATIVE=0"
    from numba.core import config

    if config.DISABLE_JIT:
        return None, "NUMBA_DISABLE_JIT=1 (the kernel calls C through numba intrinsics)"
    layout, why = _layout()
    if layout is None:
        return None, why
    _install_intrinsics()
    (model, native), (_, python) = _probe(5), _probe(5)
    for d in (native, python):  # pushed apart: contacts come and go
        d.qvel[0::6] = np.linspace(-1.0, 1.0, len(d.qvel[0::6]))
    steps = NativeSteps(model, native, layout)
    traces = [np.zeros((4, model.nq)) for _ in range(2)]
    count = steps.run(2, 3, native.qpos, traces[0])
    geoms, touching = [], []
    for k in range(3):
        mujoco.mj_step(model, python, 2)
        traces[1][k + 1] = python.qpos
        geoms.append(python.contact.geom.copy())
        touching.append(python.contact.dist < 0.0)
    same = (
        traces[0].tobytes() == traces[1].tobytes()
        and native.qvel.tobytes() == python.qvel.tobytes()
        and np.array_equal(steps.geoms[:count], np.concatenate(geoms))
        and np.array_equal(steps.touching[:count], np.concatenate(touching))
        and count > 0
    )
    return (layout, "") if same else (None, "the compiled steps differ from mj_step's")


def native_steps(model: mujoco.MjModel, data: mujoco.MjData) -> NativeSteps | None:
    """A ``NativeSteps`` for this model and data, or None where ``available()`` is False."""
    layout = _native()[0]
    return None if layout is None else NativeSteps(model, data, layout)


def available() -> bool:
    """Whether substeps can run natively (checked once per process)."""
    return _native()[0] is not None


def unavailable_reason() -> str:
    """Why ``available()`` is False ("" where it is True)."""
    return _native()[1]
