"""Worlds driven by velocity actuators against damped joints with applied forces.

A velocity actuator of gain kv pushes its slide joint with kv (u - v) for a setpoint u.
socnav_mj builds no actuators (socnav_mj.world.builder, state.VelocityDrive): each joint
carries the damping kv and ``set_setpoints`` applies kv u, so MuJoCo adds the same two
terms (nothing else acts along a horizontal slide: gravity is vertical, slides have no
Coriolis terms) and skips its actuator stages. This builds the same vector world (N = 1
stands for the single env's world; in a walled scene with shells instead of pairs)
both ways (``actuated=True`` for the actuators), puts both in the same walked state
(bench_shells.walked_state), checks that a control step from it ends in the same qpos
and qvel bit for bit, and times ``mj_step`` over control steps restarted from that state,
in alternating blocks. Prints microseconds per physics step and the actuators / damping
ratio (> 1: damping faster).

    python bench/bench_actuation.py                       # DenseSquare and SimpleCircle, N = 32
    python bench/bench_actuation.py --envs SimpleCircle --n 8 32 --blocks 9
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_shells import run, side_by_side, walked_worlds  # noqa: E402

from socnav_mj.world.builder import VectorWorld  # noqa: E402


def control_step(w: VectorWorld, start: tuple[np.ndarray, ...], setpoints: np.ndarray) -> float:
    """Seconds of one control step (10 physics steps) from ``start`` (qpos, qvel, warm
    start) under ``setpoints``."""
    qpos, qvel, warm = start
    w.data.qpos[:], w.data.qvel[:], w.data.qacc_warmstart[:] = qpos, qvel, warm
    w.state.set_setpoints(setpoints)
    t = time.perf_counter()
    mujoco.mj_step(w.model, w.data, 10)
    return time.perf_counter() - t


def compare(env_name: str, n: int, blocks: int, reps: int) -> bool:
    worlds = walked_worlds(env_name, n, {"actuators": {"actuated": True}, "damping": {}})
    w0 = worlds["actuators"]
    start = (w0.data.qpos.copy(), w0.data.qvel.copy(), w0.data.qacc_warmstart.copy())
    setpoints = np.random.default_rng(1).normal(0.0, 1.0, w0.state.ctrl.shape)
    ends = []
    for w in worlds.values():
        control_step(w, start, setpoints)
        ends.append((w.data.qpos.copy(), w.data.qvel.copy(), w.data.ncon))
    same = all(np.array_equal(a, b) for a, b in zip(ends[0][:2], ends[1][:2], strict=True))
    verdict = "bit for bit the same" if same else "DIFFERENTLY"
    print(
        f"{env_name} N = {n}: {w0.model.nu} actuators / {worlds['damping'].model.nu}; "
        f"{ends[0][2]} contacts; a control step ends {verdict}"
    )
    controls = max(reps // 10, 1)

    def block_us(name: str) -> float:
        spent = sum(control_step(worlds[name], start, setpoints) for _ in range(controls))
        return spent / (controls * 10) * 1e6

    side_by_side("mj_step", ("actuators", "damping"), block_us, blocks)
    return same


def main() -> int:
    return 0 if all(run(compare, __doc__)) else 1


if __name__ == "__main__":
    sys.exit(main())
