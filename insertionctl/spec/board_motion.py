"""A board that moves during a trial (the paper's moving-board experiment), and how a task's
`evaluation.board_motion` draws the move.

Each trial draws one move from its own seed stream, so switching the motion on changes no
other draw and runs with and without it start from the same poses: after a delay the board,
with its socket, glides to a shifted and turned pose about the socket's origin, easing in and
out, and stays there. The robot's registration (L_final) does not follow it; only the cameras
and the wrench see it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from insertionctl.pose import Pose, rotation_from_rotvec
from insertionctl.spec.task import BoardMotion

BOARD_MOTION_STREAM = 19  # SeedSequence spawn key of board-motion draws, apart from every other stream


@dataclass(frozen=True)
class BoardMove:
    start: float  # when it starts, after the trial's start (s)
    duration: float  # (s)
    shift: tuple[float, float]  # of the socket's origin, world x and y (m)
    turn: float  # about the socket's vertical axis (rad)

    def fraction(self, t: float) -> float:
        """How much of the move is done `t` seconds into the trial (smoothstep: no jump in speed)."""
        s = float(np.clip((t - self.start) / self.duration, 0.0, 1.0))
        return s * s * (3.0 - 2.0 * s)

    def as_row(self) -> tuple[float, float, float, float]:
        """For a trial's record: shift x, y (mm), turn (deg), start (s)."""
        return (self.shift[0] * 1e3, self.shift[1] * 1e3, float(np.degrees(self.turn)), self.start)


def sample_board_move(cfg: BoardMotion, rng: np.random.Generator) -> BoardMove:
    shift = rng.uniform(-1.0, 1.0, 2) * cfg.shift
    turn = rng.uniform(-1.0, 1.0) * cfg.turn
    start = rng.uniform(*cfg.start)
    return BoardMove(float(start), cfg.duration, (float(shift[0]), float(shift[1])), float(turn))


def board_move_for(cfg: BoardMotion | None, seed: int, family: int, index: int) -> BoardMove | None:
    if cfg is None:
        return None
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(BOARD_MOTION_STREAM, family, index)))
    return sample_board_move(cfg, rng)


def board_offset(move: BoardMove, pivot: np.ndarray, s: float) -> Pose:
    """The world-frame displacement of the board `s` of the way through `move`: a turn about
    the vertical through `pivot` (the socket's origin), then the shift."""
    p = np.array([pivot[0], pivot[1], 0.0])
    turn = Pose(np.zeros(3), rotation_from_rotvec([0.0, 0.0, move.turn * s]))
    return Pose(p + s * np.array([move.shift[0], move.shift[1], 0.0]), np.eye(3)) @ turn @ Pose(-p, np.eye(3))


class BoardMover:
    """Moves a cell's board along one move as its clock passes; `update` once per control tick."""

    def __init__(self, cell, move: BoardMove):
        self.cell, self.move, self.t0, self.done = cell, move, cell.time, 0.0
        self.pivot = np.asarray(cell.inserted_plug.position)

    def update(self) -> None:
        s = self.move.fraction(self.cell.time - self.t0)
        if s != self.done:
            self.cell.move_board(board_offset(self.move, self.pivot, s))
            self.done = s
