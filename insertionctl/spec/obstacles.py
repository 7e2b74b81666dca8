"""Distractor boxes on the board, and how a task's `obstacles` draws them.

A draw depends only on its own seed stream, so a trial with obstacles starts from the same
pose and grasp as the same trial without them. Boxes stand on the board's top face, clear of
the socket by `keep_out` and of each other, and wholly on the board; where a box finds no
such place in a few tries, the draw has one box fewer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from insertionctl.spec.task import Board, Obstacles, Socket

OBSTACLE_STREAM = 17  # SeedSequence spawn key of obstacle draws, apart from every other stream
PLACE_TRIES = 20


@dataclass(frozen=True)
class Obstacle:
    center: tuple[float, float]  # on the board's top face, board frame (m)
    yaw: float  # about the board's z (rad)
    size: tuple[float, float, float]  # x, y, height (m)
    rgba: tuple[float, float, float, float]

    @property
    def radius(self) -> float:
        """Of the circle around its footprint (m)."""
        return math.hypot(self.size[0], self.size[1]) / 2


def obstacle_rng(seed: int, family: int, index: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(OBSTACLE_STREAM, family, index)))


def obstacles_for(cfg: Obstacles | None, board: Board, socket: Socket, seed: int, family: int,
                  index: int) -> tuple[Obstacle, ...]:
    """The boxes of one trial or iteration; none where `cfg` is off."""
    return () if cfg is None else sample_obstacles(cfg, board, socket, obstacle_rng(seed, family, index))


def _on_board(board: Board, xy: np.ndarray, r: float) -> bool:
    return bool(abs(xy[0]) + r <= board.size[0] / 2 and abs(xy[1]) + r <= board.size[1] / 2)


def sample_obstacles(cfg: Obstacles, board: Board, socket: Socket, rng: np.random.Generator) -> tuple[Obstacle, ...]:
    count = int(rng.integers(cfg.count[0], cfg.count[1] + 1))
    origin = np.asarray(socket.position[:2], dtype=float)
    placed: list[Obstacle] = []
    for _ in range(count):
        sx, sy = rng.uniform(*cfg.size, 2)
        sz = rng.uniform(*cfg.height)
        yaw = rng.uniform(0.0, math.pi)
        rgba = cfg.colors[int(rng.integers(len(cfg.colors)))]
        r = math.hypot(sx, sy) / 2
        lo = cfg.keep_out + r
        for _ in range(PLACE_TRIES):
            # uniform over the ring's area, so boxes do not crowd its inner edge
            d = math.sqrt(rng.uniform(lo * lo, max(lo, cfg.reach) ** 2))
            a = rng.uniform(0.0, 2 * math.pi)
            xy = origin + d * np.array([math.cos(a), math.sin(a)])
            clear = all(np.hypot(*(xy - np.asarray(o.center))) >= r + o.radius for o in placed)
            if clear and _on_board(board, xy, r):
                placed.append(Obstacle((float(xy[0]), float(xy[1])), float(yaw), (float(sx), float(sy), float(sz)),
                                       tuple(float(c) for c in rgba)))
                break
    return tuple(placed)
