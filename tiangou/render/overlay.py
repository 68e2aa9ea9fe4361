"""What is drawn on a rendered frame (the same for both simulators): feet in contact, the command, a caption.

Points are put on the image with the frame's :class:`~tiangou.render.camera.View`, so the marks sit
where the simulator drew the robot. Feet: a filled green disc when in contact, a white ring in
swing. Command: an orange arrow on the ground from the base along its heading, one second of the
commanded forward speed long, and for a yaw rate an arc of one second of turn around the base.
Reference markers: small magenta dots. Caption: time, the track's caption and the command, top left.
"""

from __future__ import annotations

import math

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from tiangou.render.camera import View

_FONT: ImageFont.ImageFont | ImageFont.FreeTypeFont | None = None


def _font() -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    global _FONT
    if _FONT is None:
        _FONT = ImageFont.load_default()
    return _FONT


def _pix(view: View, pts: np.ndarray) -> list[tuple[float, float]] | None:
    xy, ok = view.project(pts)
    return [tuple(p) for p in xy] if ok.all() else None


def draw_frame(img: np.ndarray, view: View, base: np.ndarray, heading: float, feet: np.ndarray | None,
               contacts: np.ndarray | None, cmd: np.ndarray | None, markers: np.ndarray | None,
               caption: str) -> np.ndarray:
    """``img`` (H, W, 3) uint8 with the marks of the module docstring; ``base`` (3,) [m], ``heading`` [rad],
    ``feet`` (4, 3) [m], ``contacts`` (4,) bool, ``cmd`` (vx [m/s], yaw rate [rad/s]), ``markers`` (K, 3) [m]."""
    im = Image.fromarray(img)
    d = ImageDraw.Draw(im)
    r = max(2, view.height // 60)
    if markers is not None and len(markers):
        xy, ok = view.project(markers)
        for (x, y), good in zip(xy, ok, strict=True):
            if good:
                d.ellipse([x - r * 0.6, y - r * 0.6, x + r * 0.6, y + r * 0.6], fill=(230, 60, 200))
    if feet is not None:
        xy, ok = view.project(feet)
        for k, ((x, y), good) in enumerate(zip(xy, ok, strict=True)):
            if not good:
                continue
            if contacts is not None and contacts[k]:
                d.ellipse([x - r, y - r, x + r, y + r], fill=(40, 200, 70), outline=(10, 60, 20))
            else:
                d.ellipse([x - r, y - r, x + r, y + r], outline=(255, 255, 255), width=max(1, r // 2))
    if cmd is not None:
        vx, wz = float(cmd[0]), float(cmd[1])
        ground = np.array([base[0], base[1], 0.01])
        c, s = math.cos(heading), math.sin(heading)
        if abs(vx) > 1e-6:
            tip = ground + vx * np.array([c, s, 0.0])
            seg = _pix(view, np.stack([ground, tip]))
            if seg:
                _arrow(d, seg[0], seg[1], (255, 140, 0), max(2, view.height // 90))
        if abs(wz) > 1e-6:
            rad = 0.4
            angles = heading + np.linspace(0.0, wz * 1.0, 16)
            arc = ground + rad * np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
            pts = _pix(view, arc)
            if pts:
                d.line(pts, fill=(255, 140, 0), width=max(2, view.height // 90))
                _arrow(d, pts[-2], pts[-1], (255, 140, 0), max(2, view.height // 90))
    if caption:
        f = _font()
        x0, y0, x1, y1 = d.multiline_textbbox((4, 3), caption, font=f)
        d.rectangle([x0 - 2, y0 - 2, x1 + 2, y1 + 2], fill=(0, 0, 0))
        d.multiline_text((4, 3), caption, fill=(255, 255, 255), font=f)
    return np.asarray(im)


def _arrow(d: ImageDraw.ImageDraw, a: tuple[float, float], b: tuple[float, float], colour: tuple[int, int, int],
           width: int) -> None:
    d.line([a, b], fill=colour, width=width)
    ang = math.atan2(b[1] - a[1], b[0] - a[0])
    head = 3 * width + 2
    left = (b[0] - head * math.cos(ang - 0.5), b[1] - head * math.sin(ang - 0.5))
    right = (b[0] - head * math.cos(ang + 0.5), b[1] - head * math.sin(ang + 0.5))
    d.polygon([b, left, right], fill=colour)


def caption_of(t: float, label: str, cmd: np.ndarray | None) -> str:
    """The caption of one frame: ``t = 3.20 s  <label>`` and the command under it."""
    text = f"t = {t:5.2f} s  {label}".rstrip()
    if cmd is not None:
        text += f"\ncmd vx {cmd[0]:+.2f} m/s  yaw {cmd[1]:+.2f} rad/s"
    return text
