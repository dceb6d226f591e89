"""Camera frames to files: an H.264 ``video.mp4`` (imageio-ffmpeg) and JPEG bytes (Pillow).

Frames are (height, width, 3) uint8 RGB arrays, row 0 at the top. The mp4 is H.264 in
yuv420p (what browsers and players accept), so its width and height must be even: an odd
size is scaled up to the next even one by ffmpeg (``macro_block_size`` 2).
"""

from __future__ import annotations

import io
from pathlib import Path
from types import TracebackType

import imageio_ffmpeg
import numpy as np
from PIL import Image

JPEG_QUALITY = 85


def encode_jpeg(rgb: np.ndarray, quality: int = JPEG_QUALITY) -> bytes:
    """One frame as JPEG bytes (baseline, 4:2:0, ``quality`` 1-95)."""
    buf = io.BytesIO()
    Image.fromarray(rgb, "RGB").save(buf, format="JPEG", quality=quality)
    return buf.getvalue()


class VideoWriter:
    """An H.264 mp4 written frame by frame at ``fps`` frames per second of video.

    ffmpeg runs as a subprocess fed through a pipe, so encoding overlaps the caller's
    work. ``close()`` (also on leaving a ``with`` block) finishes the file; a run that
    stops early still leaves a playable video of the frames so far.
    """

    def __init__(self, path: str | Path, width: int, height: int, fps: float,
                 crf: int = 23) -> None:
        self.path, self.frames = Path(path), 0
        self.width, self.height = width, height
        self._writer = imageio_ffmpeg.write_frames(
            str(self.path), (width, height), fps=fps, codec="libx264", quality=None,
            pix_fmt_out="yuv420p", macro_block_size=2, ffmpeg_log_level="error",
            output_params=["-crf", str(crf), "-preset", "veryfast"])
        self._writer.send(None)  # start ffmpeg
        self._closed = False

    def write(self, rgb: np.ndarray) -> None:
        """Append one frame; it must have the writer's height and width."""
        if rgb.shape != (self.height, self.width, 3):
            raise ValueError(f"frame of shape {rgb.shape}, expected "
                             f"{(self.height, self.width, 3)}")
        self._writer.send(np.ascontiguousarray(rgb))
        self.frames += 1

    def close(self) -> None:
        """Finish the file (idempotent)."""
        if not self._closed:
            self._closed = True
            self._writer.close()

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def read_video(path: str | Path) -> tuple[dict, list[np.ndarray]]:
    """Decode an mp4: its ffmpeg metadata (size, fps, ...) and every frame as RGB."""
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    frames = [np.frombuffer(f, dtype=np.uint8).reshape(h, w, 3) for f in reader]
    return meta, frames
