"""RVO2 solves from compiled code (socnav_mj.crowd.rvo2_native) against rvo2's Python calls."""

import os
import subprocess
import sys

import numpy as np
import pytest

from socnav_mj.config import OrcaConfig
from socnav_mj.crowd import rvo2_native
from socnav_mj.crowd.orca import BlockSolve, OrcaSolver

SQUARE = [np.array([[2.0, -0.5], [3.0, -0.5], [3.0, 0.5], [2.0, 0.5]])]


def python_solve(solver: OrcaSolver, rows: np.ndarray) -> np.ndarray:
    """rvo2's own wrapper, one call per setter and getter (the reference)."""
    return np.array(solver.solve_rows(rows.tolist()), dtype=float)


def crowd_rows(rng: np.random.Generator, k: int) -> np.ndarray:
    """(k, 6) rows of a crowd packed into a few metres, converging on its centre."""
    pos = rng.uniform(-2.0, 2.0, (k, 2))
    vel = rng.uniform(-1.0, 1.0, (k, 2))
    pref = -pos / np.maximum(np.linalg.norm(pos, axis=1, keepdims=True), 1e-9)
    return np.hstack([pos, vel, pref])


def make_solvers(rng: np.random.Generator, sizes: list[int], obstacles: bool) -> list[OrcaSolver]:
    solvers = []
    for k in sizes:
        solver = OrcaSolver(OrcaConfig(), 0.25)
        if obstacles:
            solver.set_obstacles(SQUARE)
        solved = rng.random(k) < 0.8  # some agents unsolved: no neighbours (set_solved)
        solver.configure(rng.uniform(0.2, 0.45, k), rng.uniform(0.5, 1.5, k), solved=solved)
        solvers.append(solver)
    return solvers


def test_native_path_is_available_here():
    """Linux x86-64 (CI) must get the compiled path: a silent fallback would hide a break."""
    if sys.platform != "linux":
        pytest.skip("checked on Linux")
    assert rvo2_native.available(), rvo2_native.unavailable_reason()


@pytest.mark.parametrize("obstacles", [False, True])
def test_block_solves_are_rvo2_python_calls_bit_for_bit(obstacles):
    if not rvo2_native.available():
        pytest.skip(rvo2_native.unavailable_reason())
    rng = np.random.default_rng(3)
    sizes = [1, 6, 21, 11]
    solvers = make_solvers(rng, sizes, obstacles)
    twins = make_solvers(np.random.default_rng(3), sizes, obstacles)  # the same set-up
    block = BlockSolve(solvers, sizes)
    for _step in range(12):
        rows = np.vstack([crowd_rows(rng, k) for k in sizes])
        stepping = rng.random(len(sizes)) < 0.75
        ours = block(rows, stepping)
        starts = np.cumsum([0] + sizes)
        for j, twin in enumerate(twins):
            s, e = starts[j], starts[j + 1]
            if stepping[j]:
                ref = python_solve(twin, rows[s:e])
                assert np.abs(ref).max() > 0.0
                np.testing.assert_array_equal(ours[s:e], ref)
            else:
                np.testing.assert_array_equal(ours[s:e], 0.0)


def test_solver_solves_through_the_compiled_path_and_keeps_its_agents():
    """OrcaSolver.solve / solve_array give the wrapper's floats, also after the population
    changes size (the block is rebuilt)."""
    rng = np.random.default_rng(5)
    solver, twin = OrcaSolver(OrcaConfig(), 0.25), OrcaSolver(OrcaConfig(), 0.25)
    for k in (5, 5, 9, 2):
        radii, speeds = rng.uniform(0.25, 0.4, k), np.ones(k)
        solver.configure(radii, speeds)
        twin.configure(radii, speeds)
        rows = crowd_rows(rng, k)
        ours = solver.solve(rows[:, 0:2], rows[:, 2:4], rows[:, 4:6])
        np.testing.assert_array_equal(ours, python_solve(twin, rows))
        np.testing.assert_array_equal(solver.solve_array(rows), ours)


def test_rows_that_do_not_match_the_agents_are_refused():
    if not rvo2_native.available():
        pytest.skip(rvo2_native.unavailable_reason())
    rng = np.random.default_rng(0)
    solvers = make_solvers(rng, [3], False)
    sims = np.array([rvo2_native.address(solvers[0].sim)], dtype=np.uint64)
    with pytest.raises(ValueError, match="do not match"):
        rvo2_native.solve_blocks(sims, np.array([0, 4]), np.ones(1, bool), np.zeros((4, 6)))


def test_python_fallback_gives_the_same_floats(monkeypatch):
    rng = np.random.default_rng(9)
    sizes = [4, 7]
    rows = np.vstack([crowd_rows(rng, k) for k in sizes])
    native = BlockSolve(make_solvers(np.random.default_rng(1), sizes, True), sizes)
    monkeypatch.setattr(rvo2_native, "available", lambda: False)
    fallback = BlockSolve(make_solvers(np.random.default_rng(1), sizes, True), sizes)
    assert fallback._sims is None
    stepping = np.array([True, False])
    np.testing.assert_array_equal(fallback(rows, stepping), native(rows, stepping))
    assert np.abs(fallback(rows)).max() > 0.0


@pytest.mark.parametrize("variable", ["SOCNAV_RVO2_NATIVE=0", "NUMBA_DISABLE_JIT=1"])
def test_native_path_can_be_turned_off(variable):
    name, value = variable.split("=")
    code = (
        "from socnav_mj.crowd import rvo2_native as r; print(r.available(), r.unavailable_reason())"
    )
    env = dict(os.environ, **{name: value})
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("False ") and name in run.stdout
