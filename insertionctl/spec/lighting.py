"""The light a scene is rendered under, and how a task's `lighting` draws it.

A `Light` is relative to the cell's nominal light: factors on its diffuse and ambient parts
and a colour gain per channel, so a renderer or a real cell decides what "nominal" is. Draws
come from their own seed stream, so switching lighting on changes no other draw of a trial or
a collection iteration, and runs with and without it start from the same poses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from insertionctl.spec.task import Lighting

NOMINAL_DIRECTION = (0.3, 0.2, 1.0)  # towards the light, world axes: above, a little to +x and +y
LIGHTING_STREAM = 13  # SeedSequence spawn key of lighting draws, apart from every other stream


@dataclass(frozen=True)
class Light:
    direction: tuple[float, float, float] = NOMINAL_DIRECTION  # towards the light, world axes
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)  # gain per channel
    diffuse: float = 1.0  # factor on the nominal directional light
    ambient: float = 1.0  # factor on the nominal ambient light
    shadow: bool = False


NOMINAL = Light()


def lighting_rng(seed: int, family: int, index: int) -> np.random.Generator:
    """The lighting draws of one trial or iteration (`family` keeps trials and each kind of
    iteration apart)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(LIGHTING_STREAM, family, index)))


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _direction_within(axis: np.ndarray, spread: float, rng: np.random.Generator) -> np.ndarray:
    """Uniform on the spherical cap of half-angle `spread` around `axis`."""
    cos_t = rng.uniform(math.cos(spread), 1.0)
    phi = rng.uniform(0.0, 2 * math.pi)
    sin_t = math.sqrt(max(0.0, 1.0 - cos_t * cos_t))
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = _unit(np.cross(axis, helper))
    w = np.cross(axis, u)
    return cos_t * axis + sin_t * (math.cos(phi) * u + math.sin(phi) * w)


def sample_light(cfg: Lighting, rng: np.random.Generator) -> Light:
    direction = _direction_within(_unit(NOMINAL_DIRECTION), cfg.direction_spread, rng)
    color = rng.uniform(1.0 - cfg.color_spread, 1.0, 3)
    diffuse = rng.uniform(*cfg.intensity)
    ambient = rng.uniform(*cfg.ambient)
    ambient_off = rng.random() < cfg.ambient_off_chance
    shadow = rng.random() < cfg.shadow_chance
    return Light(tuple(float(v) for v in direction), tuple(float(c) for c in color), float(diffuse),
                 0.0 if ambient_off else float(ambient), bool(shadow))


def light_schedule(cfg: Lighting, rng: np.random.Generator, duration: float) -> tuple[tuple[float, Light], ...]:
    """(time from the start (s), light) pairs: one light at 0, then `cfg.changes` more, each
    at a moment drawn uniformly within `duration`, in time order."""
    first = sample_light(cfg, rng)
    times = np.sort(rng.uniform(0.0, duration, cfg.changes))
    return ((0.0, first),) + tuple((float(t), sample_light(cfg, rng)) for t in times)


def lights_for(cfg: Lighting | None, seed: int, family: int, index: int,
               duration: float) -> tuple[tuple[float, Light], ...]:
    """The schedule of one trial or iteration lasting `duration` (s); empty where `cfg` is off."""
    return () if cfg is None else light_schedule(cfg, lighting_rng(seed, family, index), duration)


class LightSwitch:
    """Applies a schedule to a cell as its clock passes each change; `update` once per step."""

    def __init__(self, cell, schedule: tuple[tuple[float, Light], ...]):
        self.cell, self.schedule, self.t0, self.next = cell, schedule, cell.time, 0
        self.update()

    def update(self) -> None:
        while self.next < len(self.schedule) and self.cell.time - self.t0 >= self.schedule[self.next][0] - 1e-12:
            self.cell.set_lighting(self.schedule[self.next][1])
            self.next += 1
