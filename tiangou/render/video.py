"""Encoding frames into files that play where they are opened: WebM (VP9), MP4 (H.264), GIF, a PNG poster.

The encoder is FFmpeg's, inside PyAV's wheel (``av``; libvpx and the muxers ship with it, nothing is
fetched at run time). WebM/VP9 is the default: it plays in every browser, Debian's Chromium
included, which has no H.264 decoder; MP4/H.264 (``libx264`` where the wheel has it, else OpenH264)
is for players that want it. Files are written to a temporary name and renamed, so a file that
exists is whole.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from tiangou.errors import ConfigError, EncodeError

FORMATS = ("webm", "mp4")
_CODECS = {"webm": ("libvpx-vp9", "libvpx"), "mp4": ("libx264", "libopenh264", "h264")}


@dataclass(frozen=True)
class VideoInfo:
    """What a written video holds: ``frames``, ``width`` × ``height`` [px], ``fps``, ``duration_s``, ``codec``."""

    path: Path
    frames: int
    width: int
    height: int
    fps: float
    duration_s: float
    codec: str


def _codec(fmt: str) -> str:
    import av

    names = set(av.codecs_available)
    for name in _CODECS[fmt]:
        if name in names:
            try:
                av.codec.Codec(name, "w")
                return name
            except Exception:
                continue
    raise EncodeError(f"no {fmt} encoder in this PyAV build (looked for {', '.join(_CODECS[fmt])})")


def write_video(frames: Iterable[np.ndarray], path: str | Path, fps: float, fmt: str | None = None) -> VideoInfo:
    """Encode ``frames`` (each (H, W, 3) uint8, all one size) at ``fps`` [Hz] into ``path`` (format from its
    suffix, ``.webm`` or ``.mp4``, unless ``fmt``)."""
    import av

    from tiangou.paths import atomic_write

    path = Path(path)
    fmt = fmt or path.suffix.lstrip(".").lower()
    if fmt not in FORMATS:
        raise ConfigError(f"{path}: video format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    if not fps > 0:
        raise ConfigError(f"{path}: fps must be > 0, got {fps}")
    codec = _codec(fmt)
    rate = Fraction(fps).limit_denominator(1001)
    n = 0
    size = (0, 0)  # the first frame's (width, height)
    with atomic_write(path) as tmp:
        with av.open(str(tmp), "w", format="webm" if fmt == "webm" else "mp4") as out:
            stream: av.VideoStream | None = None
            for img in frames:
                img = np.ascontiguousarray(img, dtype=np.uint8)
                if img.ndim != 3 or img.shape[2] != 3:
                    raise EncodeError(f"{path}: frame {n} has shape {img.shape}, expected (H, W, 3)")
                if stream is None:
                    size = (img.shape[1], img.shape[0])
                    if size[0] % 2 or size[1] % 2:
                        raise ConfigError(f"{path}: frame size {size[0]}x{size[1]} must be even")
                    added = out.add_stream(codec, rate=rate)
                    assert isinstance(added, av.VideoStream)  # a video codec's stream
                    stream = added
                    stream.width, stream.height, stream.pix_fmt = size[0], size[1], "yuv420p"
                    if codec.startswith("libvpx"):
                        stream.options = {"crf": "36", "b:v": "0", "deadline": "realtime", "cpu-used": "8",
                                          "row-mt": "1", "threads": "2"}
                    elif codec == "libx264":
                        stream.options = {"crf": "26", "preset": "veryfast"}
                elif (img.shape[1], img.shape[0]) != size:
                    raise EncodeError(f"{path}: frame {n} is {img.shape[1]}x{img.shape[0]}, the first {size[0]}x{size[1]}")
                for packet in stream.encode(av.VideoFrame.from_ndarray(img, format="rgb24")):
                    out.mux(packet)
                n += 1
            if stream is None:
                raise EncodeError(f"{path}: no frames to encode")
            for packet in stream.encode():
                out.mux(packet)
    return VideoInfo(path, n, size[0], size[1], float(fps), n / float(fps), codec)


def probe_video(path: str | Path) -> VideoInfo:
    """Decode every frame of a video: its frame count, size, rate, duration [s] and codec."""
    import av

    path = Path(path)
    with av.open(str(path)) as f:
        s = f.streams.video[0]
        n = sum(1 for _ in f.decode(s))
        fps = float(s.average_rate or s.guessed_rate or 0)
        dur = float(f.duration / 1e6) if f.duration else (n / fps if fps else 0.0)
        return VideoInfo(path, n, s.codec_context.width, s.codec_context.height, fps, dur, s.codec_context.name)


def write_gif(frames: list[np.ndarray], path: str | Path, fps: float) -> Path:
    """An animated GIF (loops) of ``frames`` at ``fps`` [Hz]."""
    from PIL import Image

    from tiangou.paths import atomic_write

    if not frames:
        raise EncodeError(f"{path}: no frames for the GIF")
    ims = [Image.fromarray(f).convert("P", palette=Image.Palette.ADAPTIVE, colors=128) for f in frames]
    with atomic_write(Path(path)) as tmp:
        ims[0].save(tmp, format="GIF", save_all=True, append_images=ims[1:], duration=int(round(1000 / fps)), loop=0)
    return Path(path)


def write_poster(frame: np.ndarray, path: str | Path) -> Path:
    """One frame as a PNG (the still shown before a video plays, or where a still is wanted)."""
    from PIL import Image

    from tiangou.paths import atomic_write

    with atomic_write(Path(path)) as tmp:
        Image.fromarray(frame).save(tmp, format="PNG")
    return Path(path)
