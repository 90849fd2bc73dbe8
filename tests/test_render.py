"""Rendering smoke test: frames are not blank and change over time (skipped without GL)."""

import os

import numpy as np
import pytest

from socnav_mj.env import SocNavEnv
from socnav_mj.errors import SocNavError


@pytest.fixture
def env():
    if os.environ.get("MUJOCO_GL") not in (None, "egl", "osmesa"):
        pytest.skip(f"MUJOCO_GL={os.environ['MUJOCO_GL']} is not a headless backend")
    e = SocNavEnv("SimpleCircle", render_mode="rgb_array")
    e.reset(seed=1000)
    try:
        e.render()
    except SocNavError as exc:
        pytest.skip(f"no GL backend here: {exc}")
    yield e
    e.close()


def test_frames_are_not_blank_and_change(env):
    first = env.render()
    assert first.shape == (480, 640, 3) and first.dtype == np.uint8
    assert first.std() > 5  # not a flat colour
    # the yellow robot is visible
    yellow = (first[..., 0] > 200) & (first[..., 1] > 150) & (first[..., 2] < 80)
    assert yellow.sum() > 50
    for _ in range(8):
        env.step([0.0, 1.0])
    later = env.render()
    assert np.abs(later.astype(int) - first.astype(int)).sum() > 0
    ys_first, ys_later = (
        np.nonzero(yellow)[0].mean(),
        np.nonzero((later[..., 0] > 200) & (later[..., 1] > 150) & (later[..., 2] < 80))[0].mean(),
    )
    assert ys_later < ys_first  # moving toward the goal = up in the image
