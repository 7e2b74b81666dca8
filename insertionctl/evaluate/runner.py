"""`insertionctl eval`: one task, one policy, N trials, into a run folder."""

from __future__ import annotations

import time
from pathlib import Path

from insertionctl.evaluate.report import write_summary
from insertionctl.evaluate.trials import run_trials
from insertionctl.files import write_json
from insertionctl.spec.fingerprint import spec_dict, spec_hash
from insertionctl.spec.task import TaskSpec

POLICIES = ("oracle", "straight", "spiral", "delta", "relation")
LEARNED = ("delta", "relation")


def goal_observation(cell):
    """The final-state observation (plug inserted, nominal grasp): the Relation policy's goal
    image pair, captured once per task as the paper pre-saves it."""
    cell.reset(cell.final_pose)
    cell.advance(0.1)
    return cell.observe()


def build_policy(name: str, cell, checkpoint: Path | None = None, device: str = "cpu"):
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
        raise ValueError(f"--policy: unknown policy {name!r} (choose from {', '.join(POLICIES)})")
    if checkpoint is None:
        raise ValueError(f"--policy {name}: needs a trained checkpoint (--checkpoint)")
    from insertionctl.policy.learned import LearnedModel, delta_corrector, relation_corrector

    model = LearnedModel(checkpoint, device)
    if name == "delta":
        policy = ResidualPolicy("delta", delta_corrector(model), step)
    else:
        policy = ResidualPolicy("relation", relation_corrector(model, goal_observation(cell)), step)
    policy.model = model
    return policy


def camera_for(checkpoint: Path | None):
    """Render at the resolution (and optics) the network was trained with."""
    from insertionctl.sim.cameras import CameraConfig

    if checkpoint is None:
        return CameraConfig()
    from insertionctl.learn.checkpoint import load_checkpoint

    cam = load_checkpoint(checkpoint).get("camera") or {}
    return CameraConfig(**cam) if cam else CameraConfig()


def evaluate(spec: TaskSpec, policy_name: str, trials: int, seed: int, out: Path, checkpoint: Path | None = None,
             record: int = 0, regrasp: bool = False, progress=None, device: str = "cpu", insert_only: bool = False) -> dict:
    """N trials of one policy. A multi-step task runs its whole sequence (insert, then the
    turns, switched by image similarity) unless `insert_only`."""
    from insertionctl.sim.cell import SimCell, SimConfig

    out = Path(out)
    sequence = len(spec.steps) > 1 and not insert_only
    needs_cameras = policy_name in LEARNED or record > 0 or sequence
    meta = {"task": spec.name, "policy": policy_name, "seed": seed, "spec_hash": spec_hash(spec),
            "checkpoint": str(checkpoint) if checkpoint else None, "regrasp_on_failure": regrasp,
            "sequence": [s.kind for s in spec.steps] if sequence else ["insert"]}
    write_json(out / "resolved_spec.json", spec_dict(spec))
    started = time.time()
    with SimCell(spec, SimConfig(cameras=camera_for(checkpoint)), cameras=needs_cameras) as cell:
        policy = build_policy(policy_name, cell, checkpoint, device)
        runner = _sequence_runner(cell, policy, checkpoint, device, out) if sequence else None
        rows = run_trials(cell, policy, trials, seed, out, regrasp, progress, record, runner)
    meta["wall_s"] = time.time() - started
    if not sequence:
        return write_summary(out, meta, rows)
    from insertionctl.evaluate.multistep import summarize_steps

    meta["similarity"] = spec.execution.similarity
    meta["similarity_threshold"] = spec.execution.similarity_threshold
    return write_summary(out, meta, rows, summarize_steps(rows, spec.steps))


def _sequence_runner(cell, policy, checkpoint: Path | None, device: str, out: Path):
    """Goal pairs captured in the cell (saved under out/goals) and the step-switching similarity."""
    from insertionctl.evaluate.multistep import SequenceRunner, capture_goals, make_similarity, save_goals

    kind = cell.spec.execution.similarity
    model = getattr(policy, "model", None)
    if kind == "features" and model is None and checkpoint is not None:
        from insertionctl.policy.learned import LearnedModel

        model = LearnedModel(checkpoint, device)
    goals = capture_goals(cell)
    save_goals(goals, out / "goals")
    return SequenceRunner([make_similarity(kind, g, model) for g in goals])
