"""Episode GIFs: both wrist views and a close overview, one frame per policy step."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from insertionctl.files import write_atomic


class EpisodeRecorder:
    """Collects frames while a trial runs; `save` writes `trial_NNN.gif`."""

    def __init__(self, cell, view_px: int = 128, overview: tuple[int, int] = (192, 128)):
        self.cell = cell
        self.view_px = view_px
        self.overview = overview
        self.frames: list[np.ndarray] = []

    def capture(self) -> None:
        from PIL import Image

        left, right = self.cell.render()
        w = self.view_px
        scale = lambda im: np.asarray(Image.fromarray(im).resize((w, w), Image.NEAREST))  # noqa: E731
        panels = [scale(left), scale(right)]
        ov = self.cell.overview(self.overview)
        if ov is not None:  # a real cell has no camera on the whole scene
            panels.append(np.asarray(Image.fromarray(ov).resize((int(ov.shape[1] * w / ov.shape[0]), w))))
        self.frames.append(np.concatenate(panels, axis=1))

    def gif(self, frame_s: float) -> bytes | None:
        """The frames so far as one GIF (None if there are none), and start afresh."""
        if not self.frames:
            return None
        from PIL import Image

        images = [Image.fromarray(f) for f in self.frames]
        buf = io.BytesIO()
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 * frame_s), loop=0)
        self.frames = []
        return buf.getvalue()

    def save(self, path: Path, frame_s: float) -> Path | None:
        data = self.gif(frame_s)
        if data is None:
            return None
        write_atomic(Path(path), data)
        return Path(path)
