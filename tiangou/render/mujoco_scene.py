"""Frames from MuJoCo's OpenGL renderer on a headless EGL context (Mesa's software rasteriser on a CPU).

The context is made through ``mujoco.egl`` directly, whatever ``MUJOCO_GL`` the process was started
with (``mujoco.Renderer`` picks its backend once, when ``mujoco`` is first imported); without Debian's
``libegl1 libegl-mesa0 libgl1-mesa-dri`` it is a :class:`RenderUnavailable` error saying so.

A stage model holds the floor (a checker of :data:`~tiangou.render.floor.TILE_M` squares with grid
lines, as PyBullet's frames have it), the light and the field of
view; each robot is its own model compiled from its URDF (collision geometry, as the simulator has
it) with a free base, posed by setting ``qpos`` and running forward kinematics only, then added to
the stage's scene (``mjv_addGeoms``). A ghost's geoms are drawn translucent. Shadows, reflections and
the skybox are off, and so is multisampling (``OFFSAMPLES``), and the offscreen buffer is the frame's size:
on a software rasteriser each costs more than the robots.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from tiangou.errors import RenderUnavailable
from tiangou.render.camera import View
from tiangou.render.floor import TILE_M

ROBOT_RGBA = {"go1": (0.25, 0.25, 0.28, 1.0)}
DEFAULT_RGBA = (0.55, 0.62, 0.75, 1.0)
GHOST_ALPHA = 0.3
#: multisampling of the offscreen buffer: MuJoCo's default (4) costs a software rasteriser more than the scene
OFFSAMPLES = 0

_STAGE = """
<mujoco>
  <visual><global offwidth="{w}" offheight="{h}" fovy="45"/><quality offsamples="{samples}"/><headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.70 0.73 0.76" mark="edge"
             markrgb="0.35 0.38 0.42" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="{repeat} {repeat}" texuniform="true"/>
  </asset>
  <worldbody>
    <light directional="true" pos="0 0 5" dir="-0.3 0.2 -1" castshadow="false"/>
    <geom name="floor" type="plane" size="200 200 0.1" material="grid"/>
  </worldbody>
</mujoco>
"""


def _robot_model(spec: Any) -> tuple[Any, np.ndarray, np.ndarray]:
    """The robot as a posable model: (model, leg joints' qpos addresses (12,), foot body ids (4,))."""
    from tiangou.errors import RobotSpecError

    ms = mujoco.MjSpec.from_file(str(spec.urdf_path))
    ms.compiler.fusestatic = False
    ms.compiler.discardvisual = True
    base = ms.body(spec.model.base_link)
    if base is None:
        raise RobotSpecError(f"{spec.source}: base link {spec.model.base_link!r} not found in {spec.urdf_path}")
    base.add_freejoint(name="root")
    rgba = list(ROBOT_RGBA.get(spec.name, DEFAULT_RGBA))
    for g in ms.geoms:
        g.rgba = rgba
        g.group = 0
    m = ms.compile()
    obj = mujoco.mjtObj
    qadr = np.array([m.jnt_qposadr[mujoco.mj_name2id(m, obj.mjOBJ_JOINT, j)] for j in spec.joint_names])
    feet = np.array([mujoco.mj_name2id(m, obj.mjOBJ_BODY, f) for f in spec.foot_links])
    return m, qadr, feet


class MujocoScene:
    """The stage and the robots a panel shows, on one EGL context (:meth:`pose`, :meth:`render`)."""

    simulator = "mujoco"

    def __init__(self, width: int, height: int):
        self.width, self.height = int(width), int(height)
        try:
            from mujoco.egl import GLContext
        except Exception as exc:  # ImportError, or PyOpenGL finding no libEGL
            raise RenderUnavailable(f"MuJoCo cannot render headless here: EGL is missing ({exc}); install Debian's "
                                    "libegl1 libegl-mesa0 libgl1-mesa-dri") from None
        self.stage = mujoco.MjModel.from_xml_string(_STAGE.format(w=width, h=height, samples=OFFSAMPLES,
                                                                    repeat=1.0 / (2 * TILE_M)))
        self.stage_data = mujoco.MjData(self.stage)
        mujoco.mj_forward(self.stage, self.stage_data)
        try:
            self._gl = GLContext(width, height)
            self._gl.make_current()
        except Exception as exc:
            raise RenderUnavailable(f"MuJoCo cannot make an EGL context ({exc}); install Debian's "
                                    "libegl1 libegl-mesa0 libgl1-mesa-dri") from None
        self._ctx = mujoco.MjrContext(self.stage, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._ctx)
        self.scene = mujoco.MjvScene(self.stage, maxgeom=4000)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION, mujoco.mjtRndFlag.mjRND_SKYBOX):
            self.scene.flags[flag] = 0
        self.opt, self.pert, self.cam = mujoco.MjvOption(), mujoco.MjvPerturb(), mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._models: dict[str, tuple[Any, np.ndarray, np.ndarray]] = {}
        self._posed: list[tuple[Any, Any, bool]] = []

    def pose(self, spec: Any, slot: int, pos: np.ndarray, quat: np.ndarray, q: np.ndarray,
             ghost: bool = False) -> np.ndarray:
        """Put a robot in this frame at a pose; its feet in the world (4, 3) [m] (robot frames' origins)."""
        if spec.name not in self._models:
            self._models[spec.name] = _robot_model(spec)
        m, qadr, feet = self._models[spec.name]
        d = mujoco.MjData(m)
        d.qpos[0:3] = pos
        d.qpos[3:7] = [quat[3], quat[0], quat[1], quat[2]]
        d.qpos[qadr] = q
        mujoco.mj_kinematics(m, d)
        self._posed.append((m, d, ghost))
        return d.xpos[feet].copy()

    def render(self, view: View) -> np.ndarray:
        """The frame (height, width, 3) uint8 of the robots posed since the last frame, seen from ``view``."""
        self.stage.vis.global_.fovy = view.fov
        self.cam.lookat[:] = view.target
        self.cam.distance, self.cam.azimuth, self.cam.elevation = view.distance, view.yaw, view.pitch
        mujoco.mjv_updateScene(self.stage, self.stage_data, self.opt, self.pert, self.cam,
                               mujoco.mjtCatBit.mjCAT_ALL, self.scene)
        for m, d, ghost in self._posed:
            first = self.scene.ngeom
            mujoco.mjv_addGeoms(m, d, self.opt, self.pert, mujoco.mjtCatBit.mjCAT_ALL, self.scene)
            if ghost:
                for k in range(first, self.scene.ngeom):
                    self.scene.geoms[k].rgba[3] = GHOST_ALPHA
        self._posed = []
        self._gl.make_current()
        mujoco.mjr_render(self._rect, self.scene, self._ctx)
        rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(rgb, None, self._rect, self._ctx)
        return np.flipud(rgb).copy()

    def close(self) -> None:
        if self._ctx is not None:
            self._gl.make_current()
            self._ctx.free()
            self._ctx = None
            self._gl.free()
