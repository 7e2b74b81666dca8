"""`insertionctl eval`: one task, one policy, N trials, into a run folder."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from insertionctl.cellfile import cell_key
from insertionctl.evaluate.report import write_summary
from insertionctl.evaluate.trials import GRASP_MODES, run_trials
from insertionctl.executor import LOCAL, Executor
from insertionctl.files import BadInput, check_out_folder, folder_lock, write_json
from insertionctl.spec.fingerprint import spec_dict, spec_hash
from insertionctl.spec.task import TaskSpec

POLICIES = ("oracle", "straight", "spiral", "delta", "relation")
LEARNED = ("delta", "relation")


def build_policy(name: str, cell, model=None, goal=None, bounded: bool = False):
    """The policy `name`; a learned one runs `model` (a LearnedModel), Relation toward `goal`
    (default: the final-state observation). `bounded`: a learned policy keeps to the region
    the task's localization error allows (`policy.region`)."""
    from insertionctl.policy.baselines import SpiralPolicy, oracle_policy, straight_policy
    from insertionctl.policy.base import ResidualPolicy

    ex = cell.spec.execution
    step = ex.transition_radius / ex.lowering_rate
    if name == "oracle":
        return oracle_policy(cell, step)
    if name == "straight":
        return straight_policy(step)
    if name == "spiral":
        return SpiralPolicy(step, period=ex.step_period)
    if name not in LEARNED:
        raise BadInput(f"--policy: unknown policy {name!r} (choose from {', '.join(POLICIES)})")
    if model is None:
        raise BadInput(f"--policy {name}: needs a trained checkpoint (--checkpoint)")
    from insertionctl.policy.learned import delta_corrector, relation_corrector

    if name == "delta":
        return ResidualPolicy("delta", delta_corrector(model), step, bounded=bounded)
    from insertionctl.evaluate.multistep import goal_observation

    return ResidualPolicy("relation", relation_corrector(model, goal or goal_observation(cell)), step, bounded=bounded)


def evaluate(spec: TaskSpec, policy_name: str, trials: int, seed: int, out: Path, checkpoint: Path | None = None,
             record: int = 0, regrasp: bool = False, progress=None, device: str = "cpu", insert_only: bool = False,
             grasp: str | None = None, bounded: bool = False, cell=None, executor: Executor = LOCAL) -> dict:
    """N trials of one policy, on `cell` (a `cellfile.CellFile`; default: the simulated cell
    with the network's cameras). A multi-step task runs its whole sequence (insert, then the
    turns, switched by image similarity) unless `insert_only`. `grasp`: fresh or carry
    (default: the spec's `evaluation.grasp`); `regrasp` (after a failure) needs carry. On an
    `executor` with several workers, fresh-grasp trials run on them; carry's stay sequential.
    = `prepare_evaluation(EvalConfig(...)).run(progress)`: everything is checked before `out`
    is touched. `files.FolderBusy` while another process evaluates into `out`."""
    return prepare_evaluation(EvalConfig(spec, policy_name, trials, seed, Path(out), checkpoint, record, regrasp, device,
                                         insert_only, grasp, bounded, cell, executor)).run(progress)


@dataclass
class Evaluation:
    """An evaluation whose inputs have all been checked (and its network loaded); `run` takes
    the folder's lock and writes."""

    spec: TaskSpec
    policy_name: str
    trials: int
    seed: int
    out: Path
    model: object
    record: int
    regrasp: bool
    grasp: str
    sequence: bool
    meta: dict
    bounded: bool = False
    cell: object = None  # cellfile.CellFile, or None: the simulated cell
    executor: Executor = LOCAL

    @property
    def parallel(self) -> bool:
        """Trials spread over workers: fresh grasps only (carry's depend on the previous trial)."""
        return self.grasp == "fresh" and (self.executor.is_ray or (self.executor.workers or 1) > 1)

    def run(self, progress=None) -> dict:
        with folder_lock(self.out):
            _check_resume(self.out, self.meta)  # again under the lock: another process may have written since
            return self._trials(progress)

    def _trials(self, progress) -> dict:
        from insertionctl.backend import SimConfig, cell_config, open_cell
        from insertionctl.robot.camera_rig import CameraConfig

        spec, out, model, meta = self.spec, self.out, self.model, dict(self.meta)
        needs_cameras = self.policy_name in LEARNED or self.record > 0 or self.sequence
        write_json(out / "resolved_spec.json", spec_dict(spec))
        write_json(out / "eval.json", {k: meta[k] for k in RESUME_KEYS})
        started = time.time()
        # render at the resolution (and optics) the network was trained with
        camera = model.camera_config() if model is not None else CameraConfig()
        config = SimConfig(cameras=camera) if self.cell is None else \
            cell_config(self.cell, size=camera.size, supersample=camera.supersample)
        if self.parallel:
            from insertionctl.evaluate.parallel import TrialSetup, model_files, run_fresh_trials

            setup = TrialSetup(spec, config, needs_cameras, self.policy_name, self.seed, self.record, model_files(model),
                               "cpu" if model is None else str(model.device), self.bounded, self.sequence)
            rows = run_fresh_trials(self.executor, setup, self.trials, out, progress)
            return self._summary(meta, rows, started)
        with open_cell(spec, config, cameras=needs_cameras) as cell:
            goals = None
            if self.sequence:
                from insertionctl.evaluate.multistep import capture_goals, save_goals

                goals = capture_goals(cell)
                save_goals(goals, out / "goals")
            policy = build_policy(self.policy_name, cell, model, goals[0] if goals else None, self.bounded)
            runner = _sequence_runner(cell.spec, goals, model) if self.sequence else None
            rows = run_trials(cell, policy, self.trials, self.seed, out, self.regrasp, progress, self.record, runner,
                              self.grasp)
        return self._summary(meta, rows, started)

    def _summary(self, meta: dict, rows: list[dict], started: float) -> dict:
        spec, out = self.spec, self.out
        meta["wall_s"] = time.time() - started
        if not self.sequence:
            return write_summary(out, meta, rows)
        from insertionctl.evaluate.multistep import summarize_steps

        meta["similarity"] = spec.execution.similarity
        meta["similarity_threshold"] = spec.execution.similarity_threshold
        return write_summary(out, meta, rows, summarize_steps(rows, spec.steps))


@dataclass(frozen=True)
class EvalConfig:
    """Everything one evaluation is given: what `eval` and `run`'s eval stages both build."""

    spec: TaskSpec
    policy: str
    trials: int
    seed: int
    out: Path
    checkpoint: Path | None = None  # policy.json, checkpoint.pt or their train folder
    record: int = 0
    regrasp: bool = False
    device: str = "cpu"
    insert_only: bool = False
    grasp: str | None = None  # None: the spec's evaluation.grasp
    bounded: bool = False
    cell: object = None  # cellfile.CellFile; None: the simulated cell with the network's cameras
    executor: Executor = LOCAL  # where fresh-grasp trials run


def prepare_evaluation(config: EvalConfig) -> Evaluation:
    """Check everything the user gave (settings, the checkpoint, a folder holding trials of
    other settings) without creating `out` or its lock: `files.BadInput` or
    `checkpoint.CheckpointError` (one line each) leave `out` as it was."""
    c = config
    spec, policy_name, trials, seed, checkpoint, record, regrasp = c.spec, c.policy, c.trials, c.seed, c.checkpoint, \
        c.record, c.regrasp
    device, insert_only, grasp, bounded, cell = c.device, c.insert_only, c.grasp, c.bounded, c.cell
    out = Path(c.out)
    grasp = grasp or spec.evaluation.grasp
    if grasp not in GRASP_MODES:
        raise BadInput(f"--grasp: {grasp!r} is not fresh or carry")
    if regrasp and grasp != "carry":
        raise BadInput("--regrasp: re-grasping after a failure needs --grasp carry (fresh draws a grasp every trial)")
    if policy_name not in POLICIES:
        raise BadInput(f"--policy: unknown policy {policy_name!r} (choose from {', '.join(POLICIES)})")
    if policy_name in LEARNED and checkpoint is None:
        raise BadInput(f"--policy {policy_name}: needs a trained checkpoint (--checkpoint)")
    for option, value, least in (("--trials", trials, 1), ("--seed", seed, 0), ("--record", record, 0)):
        if value < least:
            raise BadInput(f"{option}: must be {least} or more (got {value})")
    sequence = len(spec.steps) > 1 and not insert_only
    features = sequence and spec.execution.similarity == "features"
    if features and checkpoint is None:
        raise BadInput(f"{spec.source or spec.name}: execution.similarity: 'features' needs a trained network; "
                       "evaluate a learned --policy with its --checkpoint, or use similarity ncc")
    executor = c.executor
    if cell is not None and cell.backend != "sim" and (executor.is_ray or (executor.workers or 1) > 1):
        raise BadInput(f"--cell {cell.source}: a real cell has one arm, so its trials run here, one after another")
    check_out_folder(out)
    model = None
    if checkpoint is not None and (policy_name in LEARNED or features):
        from insertionctl.policy.learned import LearnedModel

        model = LearnedModel(checkpoint, device)
        if cell is not None:
            _check_cameras(cell, model)
    meta = {"task": spec.name, "policy": policy_name, "seed": seed, "spec_hash": spec_hash(spec),
            "checkpoint": str(checkpoint) if checkpoint else None, "regrasp_on_failure": regrasp, "grasp": grasp,
            "sequence": [s.kind for s in spec.steps] if sequence else ["insert"],
            "bounded": bool(bounded and policy_name in LEARNED),
            "cell": None if cell is None else cell_key(cell)}
    meta.update(scene_conditions(spec))
    _check_resume(out, meta)
    return Evaluation(spec, policy_name, trials, seed, out, model, record, regrasp, grasp, sequence, meta,
                      meta["bounded"], cell, executor)


def _check_cameras(cell, model) -> None:
    """A network sees through the optics it was trained with: the resolution follows the
    network, the optics must be the cell's."""
    import dataclasses

    trained = dataclasses.replace(model.camera_config(), size=1, supersample=1)
    here = dataclasses.replace(cell.camera, size=1, supersample=1)
    if trained != here:
        diff = ", ".join(f"{f.name} {getattr(trained, f.name)} vs {getattr(here, f.name)}" for f in dataclasses.fields(here)
                         if getattr(trained, f.name) != getattr(here, f.name))
        raise BadInput(f"--cell {cell.source}: its cameras are not the ones the network was trained with ({diff})")


# what the trials already in a run folder must share with the ones a resume would add
VARIATIONS = ("lighting", "obstacles", "grasp_yaw", "grasp_yaws", "board_motion")


def scene_conditions(spec: TaskSpec) -> dict:
    """The scene variations the trials run under (`conditions`) and those in the task's
    collection (`data_conditions`), for reports to tell the runs apart; none: nothing, so a
    summary without variations is what it was."""
    out = {}
    for key, section in (("conditions", spec.evaluation), ("data_conditions", spec.collection)):
        on = [v for v in VARIATIONS if getattr(section, v, None) is not None]
        if on:
            out[key] = on
    return out


RESUME_KEYS = ("task", "policy", "seed", "grasp", "regrasp_on_failure", "checkpoint", "sequence", "bounded", "cell")


def _check_resume(out: Path, meta: dict) -> None:
    """Refuse to append trials of another protocol to the ones in `out`. Folders from before
    `eval.json` are read from their summary; they all carried the grasp."""
    import json

    from insertionctl.evaluate.trials import read_trials

    if not read_trials(out / "trials.jsonl"):
        return
    for name in ("eval.json", "summary.json"):
        try:
            old = json.loads((out / name).read_text())
        except (OSError, json.JSONDecodeError):
            continue
        old.setdefault("grasp", "carry")
        old.setdefault("bounded", False)  # folders from before the option
        old.setdefault("cell", None)  # and from before cell files: the simulated cell
        for k in RESUME_KEYS:
            if k in old and old[k] != meta[k]:
                raise BadInput(f"{out}: holds trials with {k} {old[k]!r}, not {meta[k]!r}; "
                               "use another --out (or delete the folder) to evaluate with these settings")
        return


def _sequence_runner(spec: TaskSpec, goals, model):
    """Steps switched by the similarity of the current view to each step's goal pair."""
    from insertionctl.evaluate.multistep import SequenceRunner, make_similarity

    return SequenceRunner([make_similarity(spec.execution.similarity, g, model) for g in goals])
