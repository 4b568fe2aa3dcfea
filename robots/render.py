"""Offscreen rendering of a robot pose (PNG) or a reference motion (GIF) with ``mujoco.Renderer``.

On CPU-only machines set ``MUJOCO_GL=egl`` (``c3po.robots`` chooses it when unset on a Linux
machine without a display; MuJoCo reads it when first imported). A light and a
floor are added through ``MjSpec`` for rendering when the MJCF has none; the simulation model is
untouched. The default camera looks at the robot from the front-left, slightly from above.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from c3po.data.skeleton import CONTROL_DT
from c3po.utils.atomic import atomic_path
from c3po.utils.errors import C3POError

if TYPE_CHECKING:
    import mujoco

    from c3po.robots.robot import Robot


def _render_model(robot: Robot) -> mujoco.MjModel:
    import mujoco

    if getattr(robot, "_render_model_cache", None) is None:
        spec = robot.mj_spec()
        if not spec.lights:
            light = spec.worldbody.add_light()
            light.pos = [1.0, 1.0, 3.0]
            light.dir = [-0.3, -0.3, -1.0]
        has_floor = any(g.type == mujoco.mjtGeom.mjGEOM_PLANE for g in spec.worldbody.geoms)
        if not has_floor:
            model = spec.compile()
            data = mujoco.MjData(model)
            mujoco.mj_forward(model, data)
            lowest = float(np.min(data.geom_xpos[:, 2] - model.geom_rbound)) if model.ngeom else 0.0
            floor = spec.worldbody.add_geom()
            floor.type = mujoco.mjtGeom.mjGEOM_PLANE
            floor.size = [2.0, 2.0, 0.05]
            floor.pos = [0.0, 0.0, min(lowest, 0.0)]
            floor.rgba = [0.55, 0.6, 0.65, 1.0]
            floor.contype = 0
            floor.conaffinity = 0
        robot._render_model_cache = spec.compile()
    return robot._render_model_cache


class RobotRenderer:
    """Reusable renderer for one robot (keeps the GL context between frames)."""

    def __init__(
        self, robot: Robot, width: int = 640, height: int = 480, samples: int | None = None
    ) -> None:
        """``samples``: multisample anti-aliasing of the offscreen buffer (None: the model's,
        MuJoCo's default 4; 0: none, about half the time of a frame on a software GL)."""
        import mujoco

        self.robot = robot
        self.model = _render_model(robot)
        self.data = mujoco.MjData(self.model)
        # The offscreen framebuffer (640x480 unless the MJCF says more) must hold the image.
        vis = self.model.vis.global_
        vis.offwidth, vis.offheight = max(vis.offwidth, width), max(vis.offheight, height)
        quality = self.model.vis.quality  # read once, when the context is made
        model_samples = quality.offsamples
        if samples is not None:
            quality.offsamples = max(int(samples), 0)
        try:
            self.renderer = mujoco.Renderer(self.model, height=height, width=width)
        except Exception as exc:
            raise C3POError(
                f"cannot open an offscreen renderer (MUJOCO_GL={os.environ.get('MUJOCO_GL')}): "
                f"{' '.join(str(exc).split())}"
            ) from None
        finally:
            quality.offsamples = model_samples  # the cached model stays as compiled
        mujoco.mj_forward(self.model, self.data)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.lookat[:] = self.data.xpos[robot.torso_body]
        extent = float(robot.mj_model().stat.extent)  # the robot alone, without the floor
        self.camera.distance = 1.8 * max(extent, 0.2)
        # From the robot's front-left (torso +x, +y), looking back at it.
        xmat = self.data.xmat[robot.torso_body].reshape(3, 3)
        yaw = float(np.degrees(np.arctan2(xmat[1, 0], xmat[0, 0])))
        self.camera.azimuth = 215.0 + yaw
        self.camera.elevation = -15.0

    def __call__(self, q: np.ndarray | None = None, camera: str | int | None = None) -> np.ndarray:
        import mujoco

        self.data.qpos[:] = self.model.qpos0
        if q is not None:
            self.data.qpos[self.robot.qpos_index] = np.asarray(q, dtype=np.float64)
        mujoco.mj_forward(self.model, self.data)
        self.renderer.update_scene(self.data, camera=self.camera if camera is None else camera)
        return self.renderer.render().copy()

    def set_shadows(self, on: bool) -> None:
        """Turn shadow casting on or off. On a software GL (Mesa llvmpipe) the shadow map is
        most of a frame's cost (about 85 of 95 ms at 320x360 for NAO); videos turn it off."""
        import mujoco

        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(bool(on))

    def render_scene(
        self,
        q: np.ndarray | None = None,
        decorate: Callable[[mujoco.MjvScene], None] | None = None,
        robot: bool = True,
        camera: str | int | None = None,
    ) -> np.ndarray:
        """An image like :meth:`__call__`, with user geoms that ``decorate(scene)`` adds.

        ``robot=False`` keeps of the model only the world body's geoms (the floor) and the
        lights, so the decoration is drawn alone, seen by the same camera: a second pane of the
        same view (a skeleton beside the robot).
        """
        import mujoco

        self.data.qpos[:] = self.model.qpos0
        if q is not None:
            self.data.qpos[self.robot.qpos_index] = np.asarray(q, dtype=np.float64)
        mujoco.mj_forward(self.model, self.data)
        self.renderer.update_scene(self.data, camera=self.camera if camera is None else camera)
        scene = self.renderer.scene
        if not robot:
            # mjv_updateScene adds the model's geoms in order and the world body's come first
            keep = 0
            while keep < scene.ngeom and _is_world_geom(self.model, scene.geoms[keep]):
                keep += 1
            scene.ngeom = keep
        if decorate is not None:
            decorate(scene)
        return self.renderer.render().copy()

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates ``[..., 2]`` (column, row; may lie outside the image) of world
        points ``[..., 3]`` as the last rendered view shows them (a perspective camera)."""
        import mujoco

        scene = self.renderer.scene  # the two eyes' cameras; a mono image is seen from between
        cam = mujoco.mjv_averageCamera(scene.camera[0], scene.camera[1])
        forward, up = np.asarray(cam.forward, float), np.asarray(cam.up, float)
        right = np.cross(forward, up)
        d = np.asarray(points, float) - np.asarray(cam.pos, float)
        depth = np.maximum(d @ forward, 1e-9)
        half_h = (cam.frustum_top - cam.frustum_bottom) / 2.0
        center_v = (cam.frustum_top + cam.frustum_bottom) / 2.0
        w, h = self.renderer.width, self.renderer.height
        half_w = cam.frustum_width if cam.frustum_width > 0 else half_h * w / h
        u = ((d @ right) / depth * cam.frustum_near - cam.frustum_center) / half_w
        v = ((d @ up) / depth * cam.frustum_near - center_v) / half_h
        return np.stack(((u + 1.0) / 2.0 * w, (1.0 - v) / 2.0 * h), axis=-1)

    def close(self) -> None:
        self.renderer.close()


def _is_world_geom(model: mujoco.MjModel, geom: mujoco.MjvGeom) -> bool:
    import mujoco

    return geom.objtype == mujoco.mjtObj.mjOBJ_GEOM and model.geom_bodyid[geom.objid] == 0


def add_capsule(
    scene: mujoco.MjvScene, a: np.ndarray, b: np.ndarray, radius: float, rgba: np.ndarray
) -> None:
    """Append a capsule from ``a`` to ``b`` (world points) to ``scene``'s user geoms."""
    geom = _new_geom(scene, rgba)
    if geom is not None:
        import mujoco

        mujoco.mjv_connector(
            geom, mujoco.mjtGeom.mjGEOM_CAPSULE, float(radius),
            np.asarray(a, np.float64), np.asarray(b, np.float64),
        )  # fmt: skip


def add_sphere(scene: mujoco.MjvScene, p: np.ndarray, radius: float, rgba: np.ndarray) -> None:
    """Append a sphere at ``p`` (a world point) to ``scene``'s user geoms."""
    geom = _new_geom(scene, rgba)
    if geom is not None:
        import mujoco

        mujoco.mjv_initGeom(
            geom, mujoco.mjtGeom.mjGEOM_SPHERE, np.full(3, float(radius)),
            np.asarray(p, np.float64), np.eye(3).ravel(), np.asarray(rgba, np.float32),
        )  # fmt: skip


def _new_geom(scene: mujoco.MjvScene, rgba: np.ndarray) -> mujoco.MjvGeom | None:
    """The next free geom of ``scene`` (initialised, counted), or None when the scene is full."""
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return None
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        geom, mujoco.mjtGeom.mjGEOM_SPHERE, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
        np.asarray(rgba, np.float32),
    )  # fmt: skip
    geom.category = mujoco.mjtCatBit.mjCAT_DECOR
    scene.ngeom += 1
    return geom


def render(
    robot: Robot,
    q: np.ndarray | None = None,
    width: int = 640,
    height: int = 480,
    camera: str | int | None = None,
) -> np.ndarray:
    """An RGB image ``[height, width, 3]`` uint8 of ``robot`` at ``q`` (default: the zero pose).

    ``camera`` names a camera of the MJCF; default a free camera from the front-left.
    """
    renderer = RobotRenderer(robot, width, height)
    try:
        return renderer(q, camera)
    finally:
        renderer.close()


def _atomic_write(path: Path, write) -> Path:
    with atomic_path(path) as tmp:
        write(tmp)
    return Path(path)


def save_png(path: str | Path, image: np.ndarray) -> Path:
    """Write ``image`` as a PNG, atomically."""
    import imageio.v2 as imageio

    return _atomic_write(Path(path), lambda tmp: imageio.imwrite(tmp, image, format="png"))


def save_gif(path: str | Path, frames: list[np.ndarray], fps: float = 1.0 / CONTROL_DT) -> Path:
    """Write ``frames`` as a looping GIF at ``fps``, atomically."""
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]

    def write(tmp: str) -> None:
        images[0].save(
            tmp, format="GIF", save_all=True, append_images=images[1:],
            duration=int(round(1000.0 / fps)), loop=0,
        )  # fmt: skip

    return _atomic_write(Path(path), write)


def render_motion(
    robot: Robot, trajectory: np.ndarray, width: int = 320, height: int = 240, every: int = 1
) -> list[np.ndarray]:
    """Frames of a joint trajectory ``[T, n]`` (every ``every``-th frame)."""
    renderer = RobotRenderer(robot, width, height)
    try:
        return [renderer(q) for q in np.asarray(trajectory)[::every]]
    finally:
        renderer.close()
