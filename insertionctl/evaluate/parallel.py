"""Fresh-grasp trials spread over an executor's workers, written here in trial order.

A fresh-grasp trial depends only on (seed, trial): it draws its own grasp and start and
begins from a reset, so any worker may run it and the trials equal a sequential run's. Each
worker builds its cell and policy once from a `TrialSetup`, which carries the network as
bytes, so a worker on another machine needs no copy of the run folder.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

from insertionctl.backend import CellConfig, open_cell
from insertionctl.evaluate.trials import append_trial, episode_path, resume_trials, run_trial, trial_grip
from insertionctl.executor import Executor, worker_pool
from insertionctl.files import write_atomic
from insertionctl.spec.task import TaskSpec

GOALS = -1  # the job that returns a worker's goal observations, for the run folder's goals/*.png


@dataclass(frozen=True)
class TrialSetup:
    """What every worker builds its cell and policy from (picklable)."""

    spec: TaskSpec
    config: CellConfig
    cameras: bool
    policy: str
    seed: int
    record: int = 0  # the first `record` trials return a GIF
    model_files: tuple[tuple[str, bytes], ...] = ()  # the network's files, by name (the first is loaded)
    device: str = "cpu"
    bounded: bool = False
    sequence: bool = False


def model_files(model) -> tuple[tuple[str, bytes], ...]:
    """The files a `LearnedModel` was loaded from: its manifest and weights, or its checkpoint."""
    if model is None:
        return ()
    from insertionctl.learn.export import MANIFEST, WEIGHTS

    path = Path(model.path)
    names = [path.name] + ([WEIGHTS] if path.name == MANIFEST else [])
    return tuple((name, (path.parent / name).read_bytes()) for name in names)


class TrialWorker:
    def __init__(self, setup: TrialSetup):
        from insertionctl.evaluate.runner import _sequence_runner, build_policy

        self.setup = setup
        self.folder = None
        model = None
        if setup.model_files:
            from insertionctl.policy.learned import LearnedModel

            self.folder = Path(tempfile.mkdtemp(prefix="insertionctl-policy-"))
            for name, data in setup.model_files:
                (self.folder / name).write_bytes(data)
            model = LearnedModel(self.folder / setup.model_files[0][0], setup.device)
        self.cell = open_cell(setup.spec, setup.config, cameras=setup.cameras)
        self.goals = None
        if setup.sequence:
            from insertionctl.evaluate.multistep import capture_goals

            self.goals = capture_goals(self.cell)
        self.policy = build_policy(setup.policy, self.cell, model, self.goals[0] if self.goals else None, setup.bounded)
        self.runner = _sequence_runner(self.cell.spec, self.goals, model) if setup.sequence else run_trial

    def close(self) -> None:
        self.cell.close()
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)


def trial_job(worker: TrialWorker, trial: int):
    """(trial, its row, its GIF or None); for GOALS, ("goals", the goal observations)."""
    if trial == GOALS:
        return "goals", worker.goals
    cell, setup = worker.cell, worker.setup
    recorder = None
    if trial < setup.record and cell.has_cameras:
        from insertionctl.evaluate.recording import EpisodeRecorder

        recorder = EpisodeRecorder(cell)
    t = worker.runner(cell, worker.policy, trial, setup.seed, trial_grip(cell, setup.seed, trial), recorder)
    return trial, t.as_dict(), None if recorder is None else recorder.gif(cell.spec.execution.step_period)


def run_fresh_trials(executor: Executor, setup: TrialSetup, trials: int, out: Path, progress=None) -> list[dict]:
    """Trials `0..trials-1` (resuming `out/trials.jsonl`), appended in trial order as the
    earliest missing one comes back; `progress(t)` per trial written (`t.success`, ...)."""
    out = Path(out)
    path = out / "trials.jsonl"
    rows = resume_trials(path)
    todo = list(range(len(rows), trials))
    if not todo:
        return rows[:trials]
    jobs = ([GOALS] if setup.sequence else []) + todo
    waiting: dict[int, tuple[dict, bytes | None]] = {}
    with worker_pool(executor, TrialWorker, (setup,), len(todo)) as pool:
        for result in pool.imap_unordered(trial_job, jobs):
            if result[0] == "goals":
                from insertionctl.evaluate.multistep import save_goals

                save_goals(result[1], out / "goals")
                continue
            trial, row, gif = result
            waiting[trial] = (row, gif)
            while len(rows) in waiting:
                row, gif = waiting.pop(len(rows))
                if gif is not None:
                    write_atomic(episode_path(out, row["trial"], row["success"]), gif)
                append_trial(path, row)
                rows.append(row)
                if progress is not None:
                    progress(SimpleNamespace(**row))
    return rows[:trials]
