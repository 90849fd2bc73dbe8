"""Off-screen frames of a world with ``mujoco.Renderer`` (imported lazily).

Entry points choose the GL backend (``MUJOCO_GL=egl`` headless) before MuJoCo
is imported; this module never sets it. Shadows and reflections are off: on
software GL they cost ~5x per frame (NOTES).
"""

from __future__ import annotations

import numpy as np

from socnav_mj.errors import SocNavError
from socnav_mj.types import HumanModel
from socnav_mj.world import World
from socnav_mj.world.builder import ROBOT_RGBA

MODEL_RGBA = {
    HumanModel.ORCA: (0.25, 0.45, 0.85, 1.0),
    HumanModel.SOCIAL_FORCE: (0.85, 0.3, 0.3, 1.0),
}
STANDING_RGBA = (0.55, 0.55, 0.55, 1.0)


class FrameRenderer:
    """Top-down frames framing the scenario; humans coloured by crowd model."""

    def __init__(self, world: World, *, height: int = 480, width: int = 640) -> None:
        import mujoco

        self._mujoco = mujoco
        self.world = world
        try:
            self.renderer = mujoco.Renderer(world.model, height=height, width=width)
        except Exception as exc:  # GL context creation errors vary by backend
            raise SocNavError(
                f"could not create an OpenGL context for rendering ({type(exc).__name__}: "
                f"{str(exc).splitlines()[0] if str(exc) else ''}); set MUJOCO_GL=egl "
                "(headless, Mesa) before starting Python"
            ) from None
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.elevation = -90.0
        self.camera.azimuth = 90.0
        self.camera.orthographic = 1  # a map view: no perspective lean of the tall cylinders

    def frame_scene(self, extent: float) -> None:
        """Look straight down at the origin, showing +-extent metres vertically."""
        self.camera.lookat[:] = (0.0, 0.0, 0.0)
        self.camera.distance = 30.0
        self.world.model.vis.global_.fovy = 2.0 * extent  # orthographic: fovy is a length

    def render(self, scenario, models: np.ndarray, standing: np.ndarray) -> np.ndarray:
        """An RGB frame (H, W, 3) uint8 of the world's current state."""
        mj = self._mujoco
        model, h = self.world.model, self.world.handles
        n = len(models)
        vis = h.visual_geoms
        model.geom_rgba[vis[0]] = ROBOT_RGBA
        for i in range(n):
            rgba = STANDING_RGBA if standing[i] else MODEL_RGBA[HumanModel(int(models[i]))]
            model.geom_rgba[vis[1 + i]] = rgba
        extent = (
            1.15
            * max(
                np.abs(scenario.robot_start).max(),
                np.abs(scenario.robot_goal).max(),
                np.abs(scenario.human_starts).max(initial=0.0),
                np.abs(scenario.human_goals).max(initial=0.0),
            )
            + 1.0
        )
        self.frame_scene(extent)
        self.renderer.update_scene(self.world.data, camera=self.camera)
        flags = self.renderer.scene.flags
        flags[mj.mjtRndFlag.mjRND_SHADOW] = 0
        flags[mj.mjtRndFlag.mjRND_REFLECTION] = 0
        return self.renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()
