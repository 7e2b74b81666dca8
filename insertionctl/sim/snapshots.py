"""Pictures of a task: both wrist-camera views and an overview, at the approach and inserted poses."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet as pb

from insertionctl.files import write_figure, write_png
from insertionctl.sim.cell import SimCell


def overview_image(cell: SimCell, size: tuple[int, int] = (480, 360)) -> np.ndarray:
    """A view of the whole cell (arm included) from the front-left, rendered in the physics client."""
    target = cell.final_pose.position + np.array([-0.10, 0.0, 0.08])
    view = pb.computeViewMatrixFromYawPitchRoll(target.tolist(), 0.75, 50.0, -28.0, 0.0, 2, physicsClientId=cell.client)
    proj = pb.computeProjectionMatrixFOV(50.0, size[0] / size[1], 0.05, 5.0, physicsClientId=cell.client)
    _, _, rgba, _, _ = pb.getCameraImage(size[0], size[1], view, proj, renderer=pb.ER_TINY_RENDERER,
                                         lightDirection=[0.4, 0.3, 1.0], physicsClientId=cell.client)
    return np.asarray(rgba, dtype=np.uint8).reshape(size[1], size[0], 4)[:, :, :3].copy()


def _sheet(path: Path, title: str, panels: list[tuple[str, np.ndarray]]) -> None:
    """Labelled contact sheet of the panels, one row per pose."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = len(panels) // 3
    fig, axes = plt.subplots(rows, 3, figsize=(11, 3.6 * rows), gridspec_kw={"width_ratios": [1, 1, 1.33]})
    for ax, (label, img) in zip(np.atleast_2d(axes).ravel(), panels):
        ax.imshow(img, interpolation="nearest")
        ax.set_title(label, fontsize=10)
        ax.axis("off")
    fig.suptitle(title)
    fig.tight_layout()
    write_figure(path, fig, dpi=90)


def show_task(cell: SimCell, out_dir: Path, approach_height: float = 0.03) -> list[Path]:
    """Write left/right/overview PNGs at the approach and inserted poses, plus one labelled
    sheet; returns the paths written."""
    out_dir = Path(out_dir)
    written = []
    panels = []
    for label, height in (("approach", approach_height), ("inserted", 0.0)):
        cell.reset(cell.approach_pose(height))
        cell.advance(0.1)
        left, right = cell.render()
        overview = overview_image(cell)
        for name, img in (("left", left), ("right", right), ("overview", overview)):
            path = out_dir / f"{label}_{name}.png"
            write_png(path, img)
            written.append(path)
            panels.append((f"{label}: {name}", img))
    sheet = out_dir / "sheet.png"
    _sheet(sheet, f"{cell.spec.name}: wrist cameras ({cell.cfg.cameras.size} px) and overview", panels)
    written.append(sheet)
    return written
