"""Off-screen frames of a World with ``mujoco.Renderer`` (imported lazily).

Entry points choose the GL backend (``MUJOCO_GL=egl`` headless) before MuJoCo
is imported; this module never sets it. A frame shows the world's agents
(robot yellow; humans blue for ORCA, red for Social Force, grey once standing
at their goal), the robot's goal, fading trails, and text overlays drawn on
the pixels: time stamp, human ids and, for SARL, attention weights (also shown
as an orange halo whose opacity follows the weight). Shadows and reflections
are off: on software GL they cost ~5x per frame (NOTES). The renderer reads the
world and colours its own scene: the world's model and data are left as they were.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from socnav_mj.errors import ConfigError, SocNavError
from socnav_mj.obstacles import Obstacle
from socnav_mj.types import HumanModel
from socnav_mj.world.builder import World

ROBOT_RGBA = (0.95, 0.78, 0.1, 1.0)
MODEL_RGBA = {
    HumanModel.ORCA: (0.2, 0.45, 0.9, 1.0),
    HumanModel.SOCIAL_FORCE: (0.88, 0.25, 0.25, 1.0),
}
STANDING_RGBA = (0.55, 0.55, 0.55, 1.0)
GOAL_RGBA = (0.1, 0.75, 0.2, 0.8)
HALO_RGBA = (0.95, 0.4, 0.0)
TRAIL_STEPS = 8
LIDAR_RGBA = (220, 40, 40, 38)  # beams: faint, so the bodies under them stay visible
LIDAR_HIT_RGBA = (200, 20, 20, 255)
CAMERAS = ("top", "follow")


@dataclass(frozen=True)
class FrameState:
    """What one frame shows. Robot (2,), humans (N, 2) in m; models/standing (N,)."""

    robot: np.ndarray
    humans: np.ndarray
    models: np.ndarray
    standing: np.ndarray
    time: float
    robot_trail: np.ndarray  # (K, 2) past robot positions, oldest first
    human_trails: np.ndarray  # (K, N, 2)
    attention: np.ndarray | None = None
    lidar: tuple[np.ndarray, np.ndarray, float] | None = None
    """(world-frame beam angles, ranges, the range that means no hit) to draw, if any."""


_GL_FAILURE: str | None = None
"""Why this process could not get a GL context, once it tried: MuJoCo's GLFW backend
aborts the whole process (libc++ recursive-init guard) if asked again."""


class SceneRenderer:
    """Renders agent states of one World (the env's own, or a replay world)."""

    def __init__(
        self,
        world: World,
        *,
        width: int = 640,
        height: int = 480,
        camera: str = "top",
        extent: float = 6.0,
    ) -> None:
        import mujoco

        if camera not in CAMERAS:
            raise ConfigError(f"camera {camera!r} is not one of {', '.join(CAMERAS)}")
        self._mj = mujoco
        self.world = world
        self.width, self.height = width, height
        self.camera_mode = camera
        global _GL_FAILURE
        if _GL_FAILURE is not None:  # a second try can abort the process (GLFW, no display)
            raise SocNavError(_GL_FAILURE)
        try:
            self.renderer = mujoco.Renderer(world.model, height=height, width=width)
        except Exception as exc:  # GL context creation errors vary by backend
            first = str(exc).splitlines()[0] if str(exc) else ""
            _GL_FAILURE = (
                f"could not create an OpenGL context for rendering ({type(exc).__name__}: "
                f"{first}); set MUJOCO_GL=egl (headless, Mesa) before starting Python"
            )
            raise SocNavError(_GL_FAILURE) from None
        self.camera = mujoco.MjvCamera()
        if camera == "top":
            self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
            self.camera.elevation, self.camera.azimuth = -90.0, 90.0
            self.camera.orthographic = 1
            self.camera.lookat[:] = 0.0
        else:
            self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            self.camera.trackbodyid = int(world.handles.body_ids[0])
            self.camera.elevation, self.camera.azimuth, self.camera.distance = -35.0, 90.0, 9.0
        self.extent = extent  # after the camera: in the top view it sets the zoom
        self._font = None
        vis = world.handles.visual_geoms
        self._agent_of_geom = {int(g): i for i, g in enumerate(vis)}

    @property
    def extent(self) -> float:
        """Half-height in m of the top view (the follow view ignores it)."""
        return self._extent

    @extent.setter
    def extent(self, value: float) -> None:
        self._extent = float(value)
        if self.camera_mode == "top":
            self._top_fovy, self.camera.distance = self._calibrate_top_view(self._extent)

    # -- geometry --------------------------------------------------------------------------

    def _half_height(self, fovy: float, distance: float) -> float:
        """Half-height in m of the top view as MuJoCo itself will draw it."""
        mj, model = self._mj, self.world.model
        saved, self.camera.distance = model.vis.global_.fovy, distance
        model.vis.global_.fovy = fovy
        zver, zhor, zclip = (np.zeros(2, np.float32) for _ in range(3))
        mj.mjv_cameraFrustum(zver, zhor, zclip, model, self.camera)
        model.vis.global_.fovy = saved
        return float(zver[0])

    def _calibrate_top_view(self, extent: float) -> tuple[float, float]:
        """(global fovy, camera distance) whose orthographic view is 2 * extent m tall.

        MuJoCo changed what an orthographic free camera's ``global/fovy`` means: up to
        4.0.x it is the view height in metres; from 4.1.0 it is an angle and the height is
        2 * distance * tan(fovy / 2). Rather than branch on version numbers, ask the
        library's own frustum (``mjv_cameraFrustum``) and solve for the setting that gives
        the wanted height, then check it: the overlays (``to_pixels``) assume exactly it.
        """
        fovy, near, far = 45.0, 10.0, 20.0
        h_near, h_far = self._half_height(fovy, near), self._half_height(fovy, far)
        if np.isclose(h_near, h_far, rtol=1e-6):  # height ignores distance: fovy is a length
            fovy, distance = 2.0 * extent, 30.0
        else:  # height proportional to distance
            distance = near * extent / h_near
        got = self._half_height(fovy, distance)
        if not np.isclose(got, extent, rtol=1e-4):
            raise SocNavError(
                f"mujoco {self._mj.__version__}: the orthographic top view is {2 * got:.3f} m "
                f"tall where {2 * extent:.3f} m was set; this MuJoCo release changed the "
                "camera model again (see docs/differences.md, 'Supported MuJoCo versions')"
            )
        return fovy, distance

    def to_pixels(self, xy: np.ndarray) -> np.ndarray:
        """World (..., 2) -> pixel (..., 2) coordinates in the top view."""
        scale = self.height / (2.0 * self.extent)
        px = self.width / 2 + (xy[..., 0] - self.camera.lookat[0]) * scale
        py = self.height / 2 - (xy[..., 1] - self.camera.lookat[1]) * scale
        return np.stack([px, py], axis=-1)

    def _add_geom(self, gtype, size, pos, rgba) -> None:
        scene = self.renderer.scene
        if scene.ngeom >= scene.maxgeom:
            return
        self._mj.mjv_initGeom(
            scene.geoms[scene.ngeom],
            gtype,
            np.asarray(size, float),
            np.asarray(pos, float),
            np.eye(3).ravel(),
            np.asarray(rgba, np.float32),
        )
        scene.ngeom += 1

    # -- drawing ---------------------------------------------------------------------------

    def _colour_agents(self, s: FrameState, robot_visible: bool = True) -> None:
        """Colour the agents in the renderer's scene (the world's model keeps its own)."""
        robot = ROBOT_RGBA if robot_visible else (*ROBOT_RGBA[:3], 0.0)
        colours = [robot] + [
            STANDING_RGBA if s.standing[i] else MODEL_RGBA[HumanModel(int(m))]
            for i, m in enumerate(s.models)
        ]
        scene, geom = self.renderer.scene, self._mj.mjtObj.mjOBJ_GEOM
        for k in range(scene.ngeom):
            g = scene.geoms[k]
            agent = self._agent_of_geom.get(int(g.objid)) if g.objtype == geom else None
            if agent is not None and agent < len(colours):
                g.rgba[:] = colours[agent]

    def _decorate(self, s: FrameState, goal: np.ndarray | None, radii: np.ndarray) -> None:
        mjg = self._mj.mjtGeom
        if goal is not None:
            self._add_geom(
                mjg.mjGEOM_CYLINDER, [0.3, 0.005, 0], [goal[0], goal[1], 0.01], GOAL_RGBA
            )
        if s.attention is not None and len(s.attention):
            top = float(np.max(s.attention)) or 1.0
            for i, w in enumerate(s.attention):
                self._add_geom(
                    mjg.mjGEOM_CYLINDER,
                    [radii[i] + 0.15, 0.004, 0],
                    [s.humans[i, 0], s.humans[i, 1], 0.02],
                    (*HALO_RGBA, 0.85 * float(w) / top),
                )

    def _overlay(
        self, frame: np.ndarray, s: FrameState, title: str, radii: np.ndarray
    ) -> np.ndarray:
        from PIL import Image, ImageDraw, ImageFont

        if self._font is None:
            self._font = ImageFont.load_default(size=max(11, self.height // 36))
        img = Image.fromarray(frame)
        if self.camera_mode == "top" and s.lidar is not None:  # under the labels, see-through
            layer = Image.new("RGBA", img.size, (0, 0, 0, 0))
            self._scan(ImageDraw.Draw(layer), s)
            img = Image.alpha_composite(img.convert("RGBA"), layer).convert("RGB")
        draw = ImageDraw.Draw(img)
        draw.text((8, 6), f"t = {s.time:5.2f} s  {title}", fill=(20, 20, 20), font=self._font)
        if self.camera_mode == "top":
            self._trails(draw, s)
            pix = self.to_pixels(s.humans)
            lift = (radii + 0.35) * self.height / (2.0 * self.extent)
            for i, (x, y) in enumerate(pix):
                draw.text((x, y), str(i), fill=(255, 255, 255), font=self._font, anchor="mm")
                if s.attention is not None and len(s.attention):
                    draw.text(
                        (x, y - lift[i]),
                        f"{s.attention[i]:.2f}",
                        fill=(120, 50, 0),
                        font=self._font,
                        anchor="mm",
                    )
        return np.asarray(img)

    def _scan(self, draw, s: FrameState) -> None:
        """The lidar's beams as thin lines from the robot, a dot where one hit something."""
        angles, ranges, top = s.lidar
        ends = s.robot + ranges[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        origin = tuple(self.to_pixels(s.robot))
        pixels = self.to_pixels(ends)
        for end in pixels:
            draw.line([origin, tuple(end)], fill=LIDAR_RGBA, width=1)
        for end, r in zip(pixels, ranges, strict=True):
            if r < top:
                x, y = end
                draw.ellipse([x - 1.5, y - 1.5, x + 1.5, y + 1.5], fill=LIDAR_HIT_RGBA)

    def _trails(self, draw, s: FrameState) -> None:
        """Fading polylines of the last positions (drawn in pixels: ~100x cheaper than
        translucent 3D segments on software GL)."""
        k = len(s.robot_trail)
        if k < 2:
            return
        paths = [(self.to_pixels(s.robot_trail), ROBOT_RGBA, 3)]
        for i in range(len(s.humans)):
            base = STANDING_RGBA if s.standing[i] else MODEL_RGBA[HumanModel(int(s.models[i]))]
            paths.append((self.to_pixels(s.human_trails[:, i]), base, 2))
        backdrop = np.array([0.9, 0.9, 0.9])
        for pix, rgba, width in paths:
            for j in range(1, k):
                fade = j / k  # newer segments are stronger
                c = tuple(int(255 * v) for v in fade * np.asarray(rgba[:3]) + (1 - fade) * backdrop)
                draw.line([tuple(pix[j - 1]), tuple(pix[j])], fill=c, width=width)

    def render(
        self,
        s: FrameState,
        *,
        goal: np.ndarray | None,
        radii: np.ndarray,
        title: str = "",
        robot_visible: bool = True,
    ) -> np.ndarray:
        """An RGB frame (H, W, 3) uint8 of ``s``; the world's state must already show it.
        ``goal=None`` draws no goal and ``robot_visible=False`` no robot (a scene's still
        where the scene places neither: the env does)."""
        mj, vis = self._mj, self.world.model.vis.global_
        saved, vis.fovy = vis.fovy, self._top_fovy if self.camera_mode == "top" else 45.0
        try:  # the view angle is MuJoCo's only way to set the zoom; the model keeps its own
            self.renderer.update_scene(self.world.data, camera=self.camera)
        finally:
            vis.fovy = saved
        self._colour_agents(s, robot_visible)
        flags = self.renderer.scene.flags
        flags[mj.mjtRndFlag.mjRND_SHADOW] = 0
        flags[mj.mjtRndFlag.mjRND_REFLECTION] = 0
        self._decorate(s, goal, radii)
        return self._overlay(self.renderer.render(), s, title, radii)

    def close(self) -> None:
        self.renderer.close()


OBSTACLE_REACH = 2.0
"""m beyond the farthest start or goal within which an episode's view frames obstacles."""
OBSTACLE_MARGIN = 0.8
"""m of floor beyond a framed obstacle: the title line at the top stays clear of a wall."""


def scenario_extent(
    starts: np.ndarray,
    goals: np.ndarray,
    robot: Iterable[np.ndarray],
    obstacles: Iterable[Obstacle] = (),
) -> float:
    """Half-height in m of a view that frames every start and goal with a margin, and the
    obstacles, or their parts, within ``OBSTACLE_REACH`` of them: a room's walls, not the
    far walls of a hall."""
    pts = [np.abs(np.asarray(p)).max() for p in robot]
    if len(starts):
        pts += [np.abs(starts).max(), np.abs(goals).max()]
    reach = max(pts)
    extent = 1.1 * reach + 1.0
    box = reach + OBSTACLE_REACH
    for o in obstacles:
        outline = _outline_points(o.polygon())
        near = np.abs(outline).max(axis=1) <= box
        if near.any():
            extent = max(extent, float(np.abs(outline[near]).max()) + OBSTACLE_MARGIN)
    return extent


def _outline_points(polygon: np.ndarray, step: float = 0.05) -> np.ndarray:
    """Points along a closed polygon's edges at most ``step`` m apart (a long wall may
    cross the view with both ends outside it)."""
    ends = np.roll(polygon, -1, axis=0)
    pieces = []
    for a, b in zip(polygon, ends, strict=True):
        k = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        t = np.arange(k)[:, None] / k
        pieces.append(a + t * (b - a))
    return np.concatenate(pieces)
