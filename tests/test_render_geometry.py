"""Absolute pixel geometry of the top view, computed by hand (skipped without GL).

The other render tests compare frames with ``SceneRenderer.to_pixels``; this one does
not trust the package's own geometry at all. A hand-placed robot, human and goal must
appear at pixels worked out here from the view's definition (a ``2 * extent`` m tall
orthographic view centred on the origin), with the right sizes. A MuJoCo release that
changes the camera model (4.1.0 did: bodies drawn at twice the scale of the overlays)
fails it.
"""

import os

import numpy as np
import pytest

from socnav_mj.config import PhysicsConfig
from socnav_mj.errors import SocNavError
from socnav_mj.world import build_world

WIDTH, HEIGHT, EXTENT = 320, 240, 5.0  # 240 px for 10 m: 24 px per m, origin at (160, 120)
ROBOT, ROBOT_R = np.array([2.0, -1.0]), 0.3  # -> pixel (208, 144), radius 7.2 px
HUMAN, HUMAN_R = np.array([-2.0, 1.5]), 0.4  # -> pixel (112, 84), radius 9.6 px
GOAL = np.array([-3.0, 3.0])  # goal disc radius 0.3 m -> pixel (88, 48), radius 7.2 px


def blob(mask):
    """(centroid x, centroid y), (half width, half height) in px of a colour mask."""
    ys, xs = np.nonzero(mask)
    assert len(xs) > 20, "colour not found in the frame"
    half = np.array([xs.max() - xs.min() + 1, ys.max() - ys.min() + 1]) / 2
    return np.array([xs.mean(), ys.mean()]), half


@pytest.fixture(scope="module")
def still():
    if os.environ.get("MUJOCO_GL") not in (None, "egl", "osmesa"):
        pytest.skip(f"MUJOCO_GL={os.environ['MUJOCO_GL']} is not a headless backend")
    from socnav_mj.world.render import FrameState, SceneRenderer

    world = build_world(1, PhysicsConfig())
    world.state.reset(np.vstack([ROBOT, HUMAN]), np.array([ROBOT_R, HUMAN_R]), np.ones(2, bool))
    try:
        r = SceneRenderer(world, width=WIDTH, height=HEIGHT, extent=EXTENT)
    except SocNavError as exc:
        pytest.skip(f"no GL backend here: {exc}")
    s = FrameState(
        ROBOT,
        HUMAN[None],
        np.zeros(1, np.int8),  # ORCA: blue
        np.zeros(1, bool),
        0.0,
        ROBOT[None],
        HUMAN[None, None],
    )
    img = r.render(s, goal=GOAL, radii=np.array([HUMAN_R]))
    r.close()
    return img.astype(int)


def test_robot_human_and_goal_at_hand_computed_pixels(still):
    red, green, blue = still[..., 0], still[..., 1], still[..., 2]
    yellow = (red > 200) & (green > 150) & (blue < 90)
    human_blue = (blue > 180) & (red < 120)
    goal_green = (green > 150) & (red < 100) & (blue < 120)
    for mask, centre, radius in (
        (yellow, (208, 144), 7.2),
        (human_blue, (112, 84), 9.6),
        (goal_green, (88, 48), 7.2),
    ):
        c, half = blob(mask)
        np.testing.assert_allclose(c, centre, atol=1.5)
        np.testing.assert_allclose(half, [radius, radius], atol=1.0)


def test_human_id_overlay_at_the_same_hand_computed_pixel(still):
    # the overlay (white id "0", drawn on the pixels) agrees with the body drawn by MuJoCo
    white = (still > 240).all(axis=-1)
    ys, xs = np.nonzero(white[72:97, 100:125])
    assert len(xs) > 3
    np.testing.assert_allclose([xs.mean() + 100, ys.mean() + 72], (112, 84), atol=2.0)
