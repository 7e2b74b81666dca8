"""Which cell a pipeline stage runs on, and how it is opened.

The pipeline below the seam (`collect`, `evaluate`, `policy`, `learn`) never imports a backend:
it is given settings and calls `open_cell`, which imports the simulator (or a real arm's
driver) only when a cell is opened. Settings are plain picklable data, so worker processes
can open their own cells.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Union

from insertionctl.robot.camera_rig import CameraConfig
from insertionctl.robot.impedance import ImpedanceGains
from insertionctl.robot.setpoint import MotionLimits
from insertionctl.robot.ur_config import URConfig

if TYPE_CHECKING:
    from insertionctl.cellfile import CellFile
    from insertionctl.robot.interface import Cell
    from insertionctl.spec.task import TaskSpec


@dataclass(frozen=True)
class SimConfig:
    """The simulated cell: physics, controller and camera rig."""

    dt: float = 1e-3  # physics step (s)
    control_period: int = 8  # physics steps per setpoint update: 125 Hz
    ft_period: int = 2  # physics steps per F/T sample: 500 Hz
    solver_iterations: int = 50
    max_joint_speed: float = 6.0  # above this the simulation is declared unstable (rad/s)
    max_penetration: float = 0.002  # deeper contact is declared unstable (m)
    slip_threshold: float = 2e-4  # grasp drift (m) after which a slipping plug stays where it went
    gains: ImpedanceGains = field(default_factory=ImpedanceGains)
    motion: MotionLimits = field(default_factory=MotionLimits)
    cameras: CameraConfig = field(default_factory=CameraConfig)


@dataclass(frozen=True)
class RealConfig:
    """A real UR5e over ur_rtde, with its wrist cameras."""

    ur: URConfig
    cameras: CameraConfig
    motion: MotionLimits = field(default_factory=MotionLimits)


CellConfig = Union[SimConfig, RealConfig]


def cell_config(cell: CellFile, size: int | None = None, supersample: int | None = None) -> CellConfig:
    """The backend settings a cell file describes. `size` and `supersample`, where given, are
    the recipe's: the image resolution is a training choice, the optics are the cell's."""
    camera = cell.camera
    if size is not None:
        camera = dataclasses.replace(camera, size=size)
    if supersample is not None:
        camera = dataclasses.replace(camera, supersample=supersample)
    if cell.backend == "ur_rtde":
        assert cell.ur is not None
        return RealConfig(cell.ur, camera, cell.motion)
    return SimConfig(**cell.sim, gains=cell.gains, motion=cell.motion, cameras=camera)


def open_cell(spec: TaskSpec, config: CellConfig | None = None, cameras: bool = True) -> Cell:
    """A cell for `spec` (a context manager: close it when done). `cameras=False` skips the
    renderer (or the camera streams) where no policy or recording needs images."""
    if isinstance(config, RealConfig):
        from insertionctl.files import BadInput
        from insertionctl.robot.ur_rtde import URCell

        varied = [f"{s}.{v}" for s in ("collection", "evaluation") for v in ("lighting", "obstacles", "grasp_yaws", "grasp_yaw",
                                                                                        "board_motion")
                  if getattr(getattr(spec, s), v, None) is not None]
        if varied:
            raise BadInput(f"{spec.source or spec.name}: {', '.join(varied)}: a real cell's light, board and grasp cannot "
                           "be set by insertionctl; remove it to run there")

        return URCell(spec, config.ur, config.cameras if cameras else None, config.motion)
    from insertionctl.sim.cell import SimCell

    return SimCell(spec, config or SimConfig(), cameras=cameras)
