"""Video settings: what a section that renders (``evaluate.video``, ``retarget.video``) holds.

``fps`` frames per second of video [Hz]; ``width`` × ``height`` one panel's size [px] (a side-by-side
video is panels wide); ``camera`` a named view of the tracking camera (:data:`CAMERAS`);
``distance_m`` from the tracked base, ``pitch_deg`` below the horizon (negative looks down),
``fov_deg`` vertical field of view; ``simulator`` the renderer (``auto``: the one the walk ran in).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from tiangou.config import Section

#: named views: the camera's yaw [deg] relative to the world (``side``, ``front``, ``back``: fixed, so the
#: floor grid streams past a walking robot) or to the robot's heading (``chase``: behind it, turning with it)
CAMERAS: dict[str, tuple[float, bool]] = {
    "side": (-90.0, False),  # from +y (the robot's left when it faces +x), looking along -y
    "front": (180.0, False),
    "back": (0.0, False),
    "iso": (135.0, False),
    "chase": (0.0, True),
}
Camera = Literal["side", "front", "back", "iso", "chase"]
Renderer = Literal["auto", "pybullet", "mujoco"]


class VideoSettings(Section):
    """How a walk or clip is filmed (module docstring)."""

    enabled: bool = Field(True, description="Render videos in this section.")
    fps: float = Field(15.0, gt=0, le=60, description="Frames per second of video [Hz].")
    width: int = Field(320, ge=64, le=1920, description="Width of one panel [px] (even).")
    height: int = Field(180, ge=48, le=1080, description="Height of one panel [px] (even).")
    camera: Camera = Field("iso", description="Named view of the tracking camera: side, front, back, iso or chase.")
    distance_m: float = Field(2.6, gt=0, le=50, description="Distance of the camera from the tracked base [m].")
    pitch_deg: float = Field(-20.0, ge=-89, le=45, description="Camera pitch, negative looks down [deg].")
    fov_deg: float = Field(45.0, gt=5, lt=150, description="Vertical field of view [deg].")
    renderer: Renderer = Field("auto", description="auto: the simulator the walk ran in; or pybullet, mujoco.")
    gif: bool = Field(False, description="Also write an animated GIF (a fifth of the frames, half the size).")

    @field_validator("width", "height")
    @classmethod
    def _even(cls, v: int) -> int:
        if v % 2:
            raise ValueError(f"must be even (video codecs subsample colour by 2), got {v}")
        return v


def camera_view(name: str) -> tuple[float, bool]:
    """The (yaw [deg], follows heading) of a named camera; a clear error for an unknown one."""
    from tiangou.errors import ConfigError

    if name not in CAMERAS:
        raise ConfigError(f"video camera {name!r}: expected one of {', '.join(CAMERAS)}")
    return CAMERAS[name]
