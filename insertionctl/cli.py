"""`insertionctl` command line: thin wrappers that parse arguments, call one function, print.

Spec problems are printed one per line (`file:line: path: message`) on stderr with exit
status 2, never as a traceback.
"""

from __future__ import annotations

import json
import math

import numpy as np
from pathlib import Path

import typer

from insertionctl.cli_common import EXIT_BUSY, EXIT_INTERRUPTED, EXIT_SPEC, bad as _bad, err, out
from insertionctl.cli_cell import CELL_HELP, cell_app, load_cell_or_exit
from insertionctl.cli_common import InsertionctlError, fail as _fail, print_problems as _print_problems
from insertionctl.cli_experiment import experiment
from insertionctl.cli_common import EXECUTOR_HELP, RAY_ADDRESS_HELP, WORKERS_HELP, connect_or_exit, executor_or_exit
from insertionctl.files import BadInput, FolderBusy, check_out_file, check_out_folder, folder_lock
from insertionctl.layout import RunLayout
from insertionctl.progress import stage_progress
from insertionctl.spec import SpecError, TaskSpec, load_task, resolve_task
from insertionctl.spec.schema import json_schema
from insertionctl.units import to_mm

DEFAULT_FOV_DEG = 45.0  # = CameraConfig.fov_deg, kept here so --help does not import the simulator
DEFAULT_SUPERSAMPLE = 1  # = CameraConfig.supersample, likewise

app = typer.Typer(
    help="InsertionNet 2.0 in simulation, driven by YAML task files.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
)


def _check(fn, *args) -> None:
    """Run a `files.check_*` (or any check raising BadInput); on BadInput print it and exit 2."""
    try:
        fn(*args)
    except BadInput as e:
        _bad(str(e))


def _check_seed(seed: int, option: str = "--seed") -> None:
    if seed < 0:
        _bad(f"{option}: must be 0 or more (got {seed})")


def _check_finite(value: float, option: str) -> None:
    if not math.isfinite(value):
        _bad(f"{option}: must be a finite number (got {value})")


def _load_or_exit(task: str) -> TaskSpec:
    """Resolve `task` (a name or a path) and load it; on problems print them and exit 2."""
    try:
        return load_task(resolve_task(task))
    except SpecError as e:
        _print_problems(e)
        raise typer.Exit(EXIT_SPEC) from None


def _summary(spec: TaskSpec) -> str:
    holes = spec.socket.holes
    kinds = ", ".join(dict.fromkeys(h.profile.kind for h in holes))
    text = f"{spec.name}: {len(holes)} hole{'s' if len(holes) != 1 else ''}, {kinds}"
    for part in ("lobes", "posts"):
        n = sum(len(getattr(h, part)) for h in holes)
        text += f", {n} {part if n != 1 else part[:-1]}" if n else ""
    text += f", clearance {to_mm(spec.plug.clearance):.2f} mm"
    if len(spec.steps) > 1:
        text += f", {len(spec.steps)} steps"
    return text


def _first_sentence(text: str) -> str:
    head, dot, _ = " ".join(text.split()).partition(". ")
    return head + ("." if dot else "")


@app.command()
def validate(paths: list[str] = typer.Argument(..., metavar="PATH...", help="Task files or task names.")) -> None:
    """Check task files; print one line per problem and exit 2 if any file has problems."""
    failed = False
    for given in paths:
        try:
            path = resolve_task(given)
            spec = load_task(path)
        except SpecError as e:
            _print_problems(e)
            failed = True
            continue
        out.print(f"ok  {spec.source}  ({_summary(spec)})", style="green")
    if failed:
        raise typer.Exit(EXIT_SPEC)


@app.command()
def schema(output: Path = typer.Option(None, "--out", help="Write the schema to this file instead of stdout.")) -> None:
    """Print the JSON schema of a task file (for editor completion and checking).
    `--out` creates its folder if missing, as every other --out does."""
    from insertionctl.files import write_atomic

    if output is not None:
        _check(check_out_file, output)
    text = json.dumps(json_schema(), indent=2)
    if output is None:
        print(text)
    else:
        write_atomic(output, (text + "\n").encode("utf-8"))
        out.print(f"wrote {output}")


@app.command()
def tasks() -> None:
    """List the tasks a name finds: the shipped ones and those in ./tasks (marked local), with
    profile kinds, clearance, steps and summary."""
    from insertionctl.spec.registry import available_tasks

    failed = False
    found = available_tasks()
    width = max((len(p.stem) for p, _ in found), default=12)
    for path, local in found:
        try:
            spec = load_task(path)
        except SpecError as e:
            _print_problems(e)
            failed = True
            continue
        kinds = ",".join(dict.fromkeys(h.profile.kind for h in spec.socket.holes))
        steps = "+".join(s.kind for s in spec.steps)
        out.print(
            f"{spec.name:<{width}} {'(local) ' if local else ''}{kinds:<18} {to_mm(spec.plug.clearance):.2f} mm  {steps:<22} "
            f"{_first_sentence(spec.description)}"
        )
    if failed:
        raise typer.Exit(EXIT_SPEC)


def _camera_config(image_size: int, fov_deg: float, supersample: int = DEFAULT_SUPERSAMPLE):
    from insertionctl.robot.camera_rig import CameraConfig

    if image_size < 16 or image_size > 1024:
        _bad(f"--image-size: must be between 16 and 1024 px (got {image_size})")
    if not (math.isfinite(fov_deg) and 0 < fov_deg < 180):
        _bad(f"--fov-deg: must be a number between 0 and 180 deg (got {fov_deg})")
    return CameraConfig(size=image_size, fov_deg=fov_deg, supersample=supersample)


@app.command()
def oracle(
    task: str = typer.Option(..., "--task", help="Task name (tasks/NAME.yaml) or path."),
    trials: int = typer.Option(50, "--trials", min=1, help="Number of trials."),
    seed: int = typer.Option(0, "--seed", help="Seed of the per-trial grasp noise."),
    offset_mm: float = typer.Option(0.0, "--offset-mm", help="Aim this far beside the hole (negative control), mm."),
    out_dir: Path = typer.Option(None, "--out", help="Write trials.jsonl, summary.json and camera PNGs here."),
    image_size: int = typer.Option(64, "--image-size", help="Wrist camera resolution for the PNGs (px)."),
) -> None:
    """Insert with the true hole and plug pose known: the physics check of a task."""

    from insertionctl.evaluate.report import num, summarize_trials
    from insertionctl.files import write_json, write_jsonl, write_png
    from insertionctl.backend import SimConfig, open_cell
    from insertionctl.policy.oracle import run_oracle

    _check_seed(seed)
    _check_finite(offset_mm, "--offset-mm")
    if out_dir is not None:
        _check(check_out_folder, out_dir)
    cameras = _camera_config(image_size, DEFAULT_FOV_DEG)
    spec = _load_or_exit(task)
    cfg = SimConfig(cameras=cameras)
    with open_cell(spec, cfg, cameras=out_dir is not None) as cell:
        with stage_progress(f"oracle {spec.name}", trials, err) as bar:
            results = run_oracle(cell, trials, seed=seed, lateral_offset=offset_mm * 1e-3,
                                 progress=lambda i: bar.advance())
        rows = [r.as_dict() for r in results]
        summary = summarize_trials(rows)
        if out_dir is not None:
            left, right = cell.render()
            write_png(out_dir / "last_trial_end.png", np.concatenate([left, right], axis=1))
            cell.reset(cell.approach_pose(0.03))
            left, right = cell.render()
            write_png(out_dir / "approach.png", np.concatenate([left, right], axis=1))
            write_jsonl(out_dir / "trials.jsonl", rows)
            write_json(out_dir / "summary.json", {"task": spec.name, "policy": "oracle", "seed": seed,
                                                  "offset_mm": offset_mm, **summary})
    lo, hi = summary["success_ci95"]
    out.print(
        f"{spec.name}: oracle {summary['successes']}/{summary['trials']} inserted "
        f"({100 * summary['success_rate']:.1f}%, 95% CI {100 * lo:.1f}-{100 * hi:.1f}%), "
        f"mean time {num(summary['time_mean_s'])} s, peak force mean {num(summary['peak_force_mean_n'], '.1f')} N "
        f"max {num(summary['peak_force_max_n'], '.1f')} N, sim errors {summary['errors']}"
    )
    if out_dir is not None:
        out.print(f"wrote {out_dir}/trials.jsonl, summary.json, approach.png, last_trial_end.png")


@app.command()
def show(
    task: str = typer.Option(..., "--task", help="Task name (tasks/NAME.yaml) or path."),
    out_dir: Path = typer.Option(Path("out/show"), "--out", help="Folder for the PNGs."),
    image_size: int = typer.Option(128, "--image-size", help="Wrist camera resolution (px)."),
    fov_deg: float = typer.Option(DEFAULT_FOV_DEG, "--fov-deg", help="Wrist camera vertical field of view (deg)."),
) -> None:
    """PNGs of both wrist cameras and an overview at the approach and inserted poses."""
    from insertionctl.backend import SimConfig
    from insertionctl.sim.cell import SimCell
    from insertionctl.sim.snapshots import show_task

    _check(check_out_folder, out_dir)
    cameras = _camera_config(image_size, fov_deg)
    spec = _load_or_exit(task)
    with SimCell(spec, SimConfig(cameras=cameras)) as cell:
        paths = show_task(cell, out_dir)
    for p in paths:
        out.print(f"wrote {p}")


dataset_app = typer.Typer(help="Inspect collected datasets.", no_args_is_help=True)
app.add_typer(dataset_app, name="dataset")
app.add_typer(cell_app, name="cell")
app.command()(experiment)


def _open_dataset_or_exit(path: Path):
    from insertionctl.collect.dataset import DatasetError, open_dataset

    try:
        return open_dataset(path)
    except DatasetError as e:
        hint = ""
        folder = path if path.is_dir() else path.parent
        if (folder / "shards").is_dir() and not (folder / "dataset.h5").exists():
            hint = " (a collection was stopped before assembling: re-run the same collect command to resume)"
        err.print(f"{e}{hint}", style="red")
        raise typer.Exit(EXIT_SPEC) from None


@app.command()
def collect(
    task: str = typer.Option(..., "--task", help="Task name (tasks/NAME.yaml) or path."),
    iterations: int = typer.Option(None, "--iterations", min=1, help="Algorithm 1 iterations N (default: the spec's)."),
    unlabeled: int = typer.Option(None, "--unlabeled", min=0, help="Unlabeled samples M (default: the spec's)."),
    workers: int = typer.Option(None, "--workers", min=1, help=WORKERS_HELP.format(local=1)),
    seed: int = typer.Option(0, "--seed", help="Seed of the random targets."),
    out_dir: Path = typer.Option(None, "--out", help="Dataset folder (default runs/TASK/collect)."),
    image_size: int = typer.Option(64, "--image-size", help="Wrist camera resolution (px)."),
    supersample: int = typer.Option(DEFAULT_SUPERSAMPLE, "--supersample", min=1, max=4,
                                    help="Render k times larger and average k x k blocks (anti-aliasing)."),
    regrasp: bool = typer.Option(None, "--regrasp/--one-grasp",
                                 help="A grasp per labeled iteration, or one for all (default: the spec's "
                                      "collection.regrasp; a recipe's collect.regrasp)."),
    cell: str = typer.Option(None, "--cell", help=CELL_HELP),
    executor: str = typer.Option("local", "--executor", help=EXECUTOR_HELP),
    ray_address: str = typer.Option(None, "--ray-address", help=RAY_ADDRESS_HELP),
) -> None:
    """General Backward Learning (Algorithm 1): labeled and unlabeled samples into DIR/dataset.h5.

    Resumable: re-running the same command after a kill or Ctrl-C continues where it stopped."""

    from insertionctl.collect.runner import CollectionInterrupted, CollectSettings
    from insertionctl.collect.runner import collect as run_collect
    from insertionctl.backend import cell_config
    from insertionctl.collect.shards import ShardError
    from insertionctl.spec.task import with_regrasp

    _check_seed(seed)
    ex = executor_or_exit(executor, workers, ray_address)
    cameras = _camera_config(image_size, DEFAULT_FOV_DEG, supersample)
    config = cell_config(load_cell_or_exit(cell), size=cameras.size, supersample=cameras.supersample)
    spec = _load_or_exit(task)
    spec = with_regrasp(spec, regrasp)
    out_dir = out_dir or RunLayout.for_task(spec.name).collect
    _check(check_out_folder, out_dir)
    settings = CollectSettings(
        iterations=iterations or spec.collection.iterations,
        unlabeled=spec.collection.unlabeled if unlabeled is None else unlabeled,
        seed=seed, workers=ex.workers or 1, cell=config, executor=ex)
    connect_or_exit(ex)
    with stage_progress(f"collect {spec.name}", None, err) as bar:
        unstable = 0

        def start(todo, total):
            bar.start(todo, note=f"{total - todo} resumed")

        def step(family, index, size, reason):
            nonlocal unstable
            unstable += bool(reason)
            bar.advance(note=f"unstable {unstable}" if unstable else "")

        try:
            s = run_collect(spec, out_dir, settings, on_progress=step, on_start=start)
        except (ShardError, BadInput) as e:
            err.print(str(e), style="red")
            raise typer.Exit(EXIT_SPEC) from None
        except FolderBusy as e:
            err.print(str(e), style="red")
            raise typer.Exit(EXIT_BUSY) from None
        except CollectionInterrupted as e:
            s = e.summary
            err.print(f"interrupted: kept {s.samples} samples in {s.path} (marked incomplete); "
                      "re-run the same command to resume", style="yellow")
            raise typer.Exit(EXIT_INTERRUPTED) from None
        except InsertionctlError as e:  # a Ray cluster that cannot be joined, a worker lost again and again
            _fail(e)
    c = s.counts
    note = "up to date, nothing to do" if s.ran == 0 else f"{s.ran} iterations simulated in {s.seconds:.1f} s"
    out.print(f"{spec.name}: {s.samples} samples ({c['high']} high, {c['low']} low, {c['unlabeled']} unlabeled), "
              f"{s.unstable} unstable iterations ({s.discarded} samples discarded); {note}")
    out.print(f"wrote {s.path}")


@dataset_app.command("info")
def dataset_info(path: Path = typer.Argument(..., help="dataset.h5 or the folder holding it."),
                 as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a table.")) -> None:
    """Counts by kind, label statistics per axis, provenance."""
    from insertionctl.collect.dataset import DatasetError
    from insertionctl.collect.inspect import info
    from insertionctl.files import dumps_json

    try:
        d = info(_open_dataset_or_exit(path))
    except DatasetError as e:
        _bad(str(e))
    if as_json:
        print(dumps_json(d, indent=2))  # strict JSON: a statistic without samples is null
        return
    c = d["counts"]
    out.print(f"{d['path']}: task {d['task']} (spec {d['spec_hash']}), seed {d['seed']}, "
              f"{'complete' if d['complete'] else 'INCOMPLETE'}")
    out.print(f"samples {d['samples']}: high {c['high']}, low {c['low']}, unlabeled {c['unlabeled']}; "
              f"{d['iterations']} iterations, {d['unstable_iterations']} unstable ({d['discarded_samples']} samples discarded)")
    out.print(f"images {d['image_size_px']} px; {d['bytes'] / 1e6:.2f} MB, {d['bytes_per_sample'] / 1e3:.1f} kB per sample")
    out.print("label L_final - E   unit      mean      std       min       max   median|x|")
    for r in d["labels"]:
        out.print(f"  {r['axis']:<17} {r['unit']:<4} {r['mean']:9.2f} {r['std']:8.2f} {r['min']:9.2f} {r['max']:9.2f} "
                  f"{r['median_abs']:9.2f}")


@dataset_app.command("show")
def dataset_show(path: Path = typer.Argument(..., help="dataset.h5 or the folder holding it."),
                 out_file: Path = typer.Option(Path("out/dataset_grid.png"), "--out", help="PNG to write."),
                 count: int = typer.Option(16, "--count", min=1, max=256, help="Samples on the sheet."),
                 seed: int = typer.Option(0, "--seed", help="Which samples (random pick).")) -> None:
    """A contact sheet of stereo pairs with their labels."""
    from insertionctl.collect.dataset import DatasetError
    from insertionctl.collect.inspect import contact_sheet

    _check_seed(seed)
    _check(check_out_file, out_file)
    ds = _open_dataset_or_exit(path)
    try:
        written = contact_sheet(ds, out_file, count=count, seed=seed)
    except DatasetError as e:
        _bad(str(e))
    out.print(f"wrote {written}")


@dataset_app.command("export")
def dataset_export(path: Path = typer.Argument(..., help="dataset.h5 or the folder holding it."),
                   fmt: str = typer.Option("lerobot", "--format", help="Output format: lerobot (LeRobot v3.0)."),
                   out_dir: Path = typer.Option(..., "--out", help="New (or empty) folder for the exported dataset.")) -> None:
    """The dataset in another library's format: LeRobot v3.0, one episode per iteration,
    lossless PNG images (needs the \\[lerobot] extra)."""
    from insertionctl.collect.dataset import DatasetError
    from insertionctl.collect.lerobot import ExportError, export_lerobot

    if fmt != "lerobot":
        _bad(f"--format: unknown format {fmt!r} (choose from lerobot)")
    _check(check_out_folder, out_dir)
    ds = _open_dataset_or_exit(path)
    try:
        with stage_progress("export", None, err) as bar:
            def episode_done(episode: int, episodes: int) -> None:
                if episode == 0:
                    bar.start(episodes)
                bar.update(episode + 1)

            done = export_lerobot(ds, out_dir, progress=episode_done)
    except (DatasetError, ExportError) as e:
        _bad(str(e))
    out.print(f"{ds.attrs['task']}: {done['episodes']} episodes, {done['frames']} frames at {done['fps']:g} fps "
              f"in {done['files']} data file(s)")
    out.print(f"wrote {done['path']}")


def _load_recipe_or_exit(recipe: str | None):
    from insertionctl.learn.recipe import RecipeError, load_recipe, resolve_recipe

    try:
        return load_recipe(resolve_recipe(recipe))
    except RecipeError as e:
        for line in str(e).splitlines():
            err.print(line, style="red")
        raise typer.Exit(EXIT_SPEC) from None


@app.command()
def train(
    task: str = typer.Option(None, "--task", help="Task name or path; a,b,c trains one network on several tasks."),
    recipe: str = typer.Option(None, "--recipe", help="Recipe name (recipes/NAME.yaml) or path (default: default)."),
    dataset: list[Path] = typer.Option(None, "--dataset", help="dataset.h5 (or its folder) per task; default runs/TASK/collect."),
    out_dir: Path = typer.Option(None, "--out", help="Output folder (default runs/TASK/train)."),
    steps: int = typer.Option(None, "--steps", min=1, help="Override the recipe's optimiser steps."),
    device: str = typer.Option(None, "--device", help="auto, cpu or cuda (default: the recipe's)."),
    restart: bool = typer.Option(False, "--restart", help="Ignore an existing checkpoint in the output folder."),
    init: Path = typer.Option(None, "--init", help="Fine-tune: start from this pretrained checkpoint's weights "
                                                   "(default: the recipe's train.init)."),
    executor: str = typer.Option("local", "--executor", help="local: train here; ray: as one task on a Ray cluster node "
                                                             "with the CPUs (and GPU) the recipe declares."),
    ray_address: str = typer.Option(None, "--ray-address", help=RAY_ADDRESS_HELP),
) -> None:
    """Train the multi-objective network (contrastive + Delta + Relation) on collected data.

    Resumes from OUT/checkpoint.pt when it was made by the same recipe on the same data.
    With --init, starts from a pretrained network (e.g. the transfer recipe's) instead."""
    import dataclasses

    from insertionctl.collect.dataset import DatasetError
    from insertionctl.learn.checkpoint import CheckpointError
    from insertionctl.learn.trainer import TrainConfig, prepare_training, validation_table

    ex = executor_or_exit(executor, None, ray_address)
    r = _load_recipe_or_exit(recipe)
    names = [n for n in (task.split(",") if task else list(r.tasks)) if n]
    if not names:
        err.print("--task: give a task (or a recipe with `tasks:`)", style="red")
        raise typer.Exit(EXIT_SPEC)
    specs = [_load_or_exit(n) for n in names]
    paths = list(dataset) if dataset else [RunLayout.for_task(s.name).dataset for s in specs]
    if len(paths) != len(specs):
        err.print(f"--dataset: {len(paths)} given for {len(specs)} tasks", style="red")
        raise typer.Exit(EXIT_SPEC)
    out_dir = out_dir or RunLayout.for_task("+".join(s.name for s in specs)).train
    _check(check_out_folder, out_dir)
    for s, p in zip(specs, paths):
        ds = _open_dataset_or_exit(p) if (p.exists() or p.parent.exists()) else None
        if ds is None:
            _bad(f"{p}: no dataset; run `insertionctl collect --task {s.name}` first")
        if ds.attrs.get("task") != s.name:
            _bad(f"{ds.path}: holds task {ds.attrs.get('task')!r}, not {s.name!r}")
        _verify_dataset(ds)
    if steps:
        r = dataclasses.replace(r, train=dataclasses.replace(r.train, steps=steps))
    if init is None and r.init is not None:  # the recipe's train.init, as `run` reads it
        init = Path(r.init)
    config = TrainConfig(r, tuple(paths), out_dir, device, init, restart)
    try:
        trainer = prepare_training(config)
    except (CheckpointError, DatasetError, BadInput) as e:  # anything else is a bug: its traceback, exit 1
        _bad(str(e))
    if ex.is_ray:
        _train_on_cluster(ex, config, names, trainer.step)
        return
    resumed = trainer.step
    t0 = trainer.step
    with stage_progress(f"train {'+'.join(names)} ({trainer.device.type})", r.train.steps, err) as bar:
        bar.start(r.train.steps, completed=t0)

        def on_step(row):
            bar.update(row["step"], note=_loss_note(row))

        try:
            result = trainer.fit(on_step)
        except FolderBusy as e:
            err.print(str(e), style="red")
            raise typer.Exit(EXIT_BUSY) from None
        except KeyboardInterrupt:
            err.print(f"interrupted at step {trainer.step}: checkpoint saved in {out_dir}; re-run to resume", style="yellow")
            raise typer.Exit(EXIT_INTERRUPTED) from None
    note = f"resumed at step {resumed}, " if resumed else ""
    out.print(f"trained {'+'.join(names)}: {result.steps} steps ({note}{result.steps - t0} this run, {result.seconds:.0f} s) "
              f"on {trainer.device.type}")
    if result.validation:
        out.print(validation_table(result.validation).rstrip())
    out.print(f"wrote {out_dir}/policy.json, policy.safetensors, checkpoint.pt, losses.csv, losses.png, validation.json, validation.md")


def _loss_note(row: dict) -> str:
    return " ".join(f"{k[:5]} {row[k]:.3f}" for k in ("total", "delta", "relation", "contrastive") if k in row)


def _train_on_cluster(ex, config, names, start: int) -> None:
    """`train --executor ray`: the checks are done here; the steps run on a cluster node."""
    from insertionctl.executor.ray_train import train_on_cluster
    from insertionctl.learn.trainer import validation_table

    connect_or_exit(ex)
    steps = config.recipe.train.steps
    with stage_progress(f"train {'+'.join(names)} (ray)", steps, err) as bar:
        bar.start(steps, completed=start)
        try:
            validation = train_on_cluster(ex, config, lambda row: bar.update(row["step"], note=_loss_note(row)))
        except KeyboardInterrupt:
            err.print(f"interrupted: the cluster's training was stopped; {config.out} keeps its last checkpoint from "
                      "before this run", style="yellow")
            raise typer.Exit(EXIT_INTERRUPTED) from None
        except InsertionctlError as e:
            _fail(e)
    out.print(f"trained {'+'.join(names)} on the Ray cluster: {steps} steps")
    if validation:
        out.print(validation_table(validation).rstrip())
    out.print(f"wrote {config.out}/policy.json, policy.safetensors, checkpoint.pt, losses.csv, losses.png, "
              "validation.json, validation.md")


def _verify_dataset(ds) -> None:
    """Read a dataset through once: a damaged chunk is refused now, not at some step of the
    training. (Its goal and labeled samples the trainer checks as it loads them.)"""
    from insertionctl.collect.dataset import DatasetError

    try:
        ds.verify()
    except DatasetError as e:
        _bad(str(e))


@app.command("eval")
def eval_cmd(
    task: str = typer.Option(..., "--task", help="Task name (tasks/NAME.yaml) or path."),
    policy: str = typer.Option(None, "--policy", help="oracle, straight, spiral, delta or relation (default: the spec's)."),
    trials: int = typer.Option(None, "--trials", min=1, help="Consecutive trials (default: the spec's, 200)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the trial targets and grasps."),
    checkpoint: Path = typer.Option(None, "--checkpoint", help="Trained network: policy.json, checkpoint.pt or their folder "
                                                           "(default runs/TASK/train: its policy)."),
    out_dir: Path = typer.Option(None, "--out", help="Run folder (default runs/TASK/eval/POLICY)."),
    record: int = typer.Option(0, "--record", min=0, help="Write GIFs of the first K trials."),
    regrasp: bool = typer.Option(False, "--regrasp", help="With --grasp carry: re-grasp the plug after a failed trial."),
    grasp: str = typer.Option(None, "--grasp", help="fresh: a new grasp draw per trial; carry: the previous trial's, as the "
                                                    "paper (default: the spec's evaluation.grasp, fresh)."),
    insert_only: bool = typer.Option(False, "--insert-only", help="Multi-step task: run only its insert step."),
    bounded: bool = typer.Option(False, "--bounded", help="A learned policy keeps to the region the task's localization "
                                                          "error allows, and a trial that leaves it stops as a failure."),
    cell: str = typer.Option(None, "--cell", help=CELL_HELP + " Default: sim, with the network's cameras."),
    workers: int = typer.Option(None, "--workers", min=1, help=WORKERS_HELP.format(local=1) + " Fresh grasps only: "
                                                                 "carry's trials run one after another."),
    executor: str = typer.Option("local", "--executor", help=EXECUTOR_HELP),
    ray_address: str = typer.Option(None, "--ray-address", help=RAY_ADDRESS_HELP),
) -> None:
    """The paper's test procedure: N consecutive trials of Algorithm 2 from random targets.

    A multi-step task (a key and lock) runs its whole sequence: insert, then each turn, switched
    by the similarity to the step's goal image pair. Resumes a run folder that already holds
    some trials (Ctrl-C keeps the finished ones)."""

    from insertionctl.evaluate.runner import LEARNED, EvalConfig, prepare_evaluation
    from insertionctl.learn.checkpoint import CheckpointError

    _check_seed(seed)
    ex = executor_or_exit(executor, workers, ray_address)
    if out_dir is not None:
        _check(check_out_folder, out_dir)
    spec = _load_or_exit(task)
    policy = policy or spec.execution.policy
    trials = trials or spec.evaluation.trials
    if policy in LEARNED and checkpoint is None:
        layout = RunLayout.for_task(spec.name)
        checkpoint = layout.train if layout.train.is_dir() else layout.checkpoint  # names the file it lacks
    if policy not in LEARNED:
        checkpoint = None
    out_dir = out_dir or RunLayout.for_task(spec.name).eval(policy)
    cell_file = None if cell is None else load_cell_or_exit(cell)
    try:  # every check (and loading the network) before the folder, its lock or the progress bar
        evaluation = prepare_evaluation(EvalConfig(spec, policy, trials, seed, out_dir, checkpoint, record, regrasp,
                                                   insert_only=insert_only, grasp=grasp, bounded=bounded, cell=cell_file,
                                                   executor=ex))
    except (CheckpointError, BadInput) as e:  # anything else is a bug: its traceback, exit 1
        _bad(str(e))
    if evaluation.parallel:
        connect_or_exit(ex)
    elif ex.is_ray or (ex.workers or 1) > 1:
        err.print("--grasp carry: each trial starts with the grip the last one left, so the trials run one after "
                  "another, here", style="yellow")
    word = "completed" if len(spec.steps) > 1 and not insert_only else "inserted"
    with stage_progress(f"eval {spec.name} {policy}", trials, err) as bar:
        ok = {"n": 0, "s": 0}

        def progress(t):
            ok["n"] += 1
            ok["s"] += bool(t.success)
            bar.advance(note=f"{ok['s']}/{ok['n']} {word}")

        try:
            s = evaluation.run(progress)
        except BadInput as e:  # what the folder held changed since prepare_evaluation() looked
            err.print(str(e), style="red")
            raise typer.Exit(EXIT_SPEC) from None
        except FolderBusy as e:
            err.print(str(e), style="red")
            raise typer.Exit(EXIT_BUSY) from None
        except KeyboardInterrupt:
            err.print(f"interrupted: finished trials kept in {out_dir}/trials.jsonl; re-run to resume", style="yellow")
            raise typer.Exit(EXIT_INTERRUPTED) from None
        except InsertionctlError as e:  # a Ray cluster that cannot be joined, a worker lost again and again
            _fail(e)
    _print_summary(s, word)
    out.print(f"wrote {out_dir}/trials.jsonl, summary.json, table.md" + (", goals/*.png" if "steps" in s else "")
              + (", episodes/*.gif" if record else ""))


def _print_summary(s: dict, word: str) -> None:
    """One line per eval summary, and the per-step table of a multi-step run."""
    from insertionctl.evaluate.report import num, steps_table

    lo, hi = s["success_ci95"]  # a summary read back from its file has null where it had NaN
    out.print(f"{s['task']} {s['policy']}: {s['successes']}/{s['trials']} {word} ({100 * s['success_rate']:.1f}%, "
              f"95% CI {100 * lo:.1f}-{100 * hi:.1f}%), mean time {num(s['time_mean_s'])} s, "
              f"peak force mean {num(s['peak_force_mean_n'], '.1f')} N max {num(s['peak_force_max_n'], '.1f')} N, "
              f"sim errors {s['errors']}")
    if "steps" in s:
        out.print(steps_table(s["steps"]).rstrip())


@app.command()
def report(
    runs: list[Path] = typer.Argument(..., help="Eval run folders (or folders holding them, e.g. a benchmark's runs/bench)."),
    out_dir: Path = typer.Option(Path("out/report"), "--out", help="Folder for report.md and report.png "
                                                                   "(and benchmark.md, benchmark.png)."),
) -> None:
    """Merge eval runs into one Markdown table and one plot (success and time per task and policy).

    Runs of a benchmark (`run TASKS... --seeds 0,1 --recipe benchmark`: TASK/seedS folders, or
    several tasks) also get benchmark.md and benchmark.png: learned policy per seed beside the
    spiral search and the oracle, the 97.5% target, and the network's held-out errors."""
    import shlex

    from insertionctl.evaluate import benchmark
    from insertionctl.evaluate.report import find_summaries, markdown_table, plot_runs
    from insertionctl.files import write_atomic

    _check(check_out_folder, out_dir)
    try:  # every file read and checked before anything is written
        found = find_summaries(runs)
        bench = benchmark.build(found)
    except (FileNotFoundError, BadInput) as e:
        _bad(str(e))
    summaries = [s for _, s in found]
    table = markdown_table(summaries)
    write_atomic(out_dir / "report.md", table.encode())
    plot_runs(summaries, out_dir / "report.png")
    out.print(table.rstrip())
    out.print(f"wrote {out_dir}/report.md, report.png")
    if bench is not None:
        command = shlex.join(["insertionctl", "report", *map(str, runs), "--out", str(out_dir)])
        benchmark.write(bench, out_dir, command)
        out.print(benchmark.target_lines(bench).rstrip())
        out.print(f"wrote {out_dir}/benchmark.md, benchmark.png")


def _parse_seeds(text: str | None) -> list[int] | None:
    if text is None:
        return None
    try:
        seeds = [int(part) for part in text.split(",")]
    except ValueError:
        seeds = []
    if not seeds or any(s < 0 for s in seeds):
        _bad(f"--seeds: give non-negative whole numbers separated by commas, e.g. 0,1 (got {text!r})")
    return seeds


ONLY_HELP = ("Run only this stage (collect, train, eval or eval:POLICY) and the stages it reads: "
             "eval:spiral alone, say.")


@app.command()
def run(
    paths: list[str] = typer.Argument(None, metavar="[TASK_FILE]...", help="Task files (or use --task)."),
    task: str = typer.Option(None, "--task", help="Task name or path; a,b,c runs several."),
    recipe: str = typer.Option(None, "--recipe", help="Recipe name or path (default: default)."),
    seeds: str = typer.Option(None, "--seeds", help="Training seeds, e.g. 0,1: each task runs once per seed."),
    out_dir: Path = typer.Option(None, "--out", help="Run folder (default runs/TASK); with several tasks or "
                                                     "--seeds, the folder holding TASK or TASK/seedS (default runs)."),
    dry_run: bool = typer.Option(False, "--dry-run", help="Print the plan only."),
    force: list[str] = typer.Option(None, "--force", help="Re-run this stage (collect, train, eval) and what follows."),
    only: list[str] = typer.Option(None, "--only", help=ONLY_HELP),
    cell: str = typer.Option(None, "--cell", help=CELL_HELP),
    workers: int = typer.Option(None, "--workers", min=1, help="Workers per collect and eval stage (default: the "
                                                               "recipe's collect.workers and eval.workers here, one per "
                                                               "cluster CPU with ray)."),
    executor: str = typer.Option("local", "--executor", help=EXECUTOR_HELP),
    ray_address: str = typer.Option(None, "--ray-address", help=RAY_ADDRESS_HELP),
) -> None:
    """Compile spec + recipe into stages (collect -> train -> eval), reuse the up-to-date ones, run the rest.

    Several tasks (`run tasks/*.yaml`) and training seeds (`--seeds 0,1`) run one after the
    other, each in its own folder; every plan is checked before the first stage runs. With
    --executor ray they run at once on the cluster, each stage as soon as its inputs are made."""
    from insertionctl.pipeline import plan, run_targets

    given = list(paths or []) + [t for t in (task.split(",") if task else []) if t]
    if not given:
        err.print("give a task file or --task NAME", style="red")
        raise typer.Exit(EXIT_SPEC)
    ex = executor_or_exit(executor, workers, ray_address, local_default=None)  # None: the recipe's, or the cluster's CPUs
    specs = [_load_or_exit(g) for g in given]
    r = _load_recipe_or_exit(recipe)
    cell_file = None if cell is None else load_cell_or_exit(cell)
    seed_list = _parse_seeds(seeds)
    stage_names_or_exit(force, only)
    if out_dir is not None:
        _check(check_out_folder, out_dir)
    forced = set(force or [])
    try:
        targets = run_targets(specs, r, out_dir, seed_list)
        plans = [(t, plan(t.spec, t.recipe, t.folder, forced, cell_file)) for t in targets]
    except (BadInput, SpecError) as e:
        err.print(str(e), style="red")
        raise typer.Exit(EXIT_SPEC) from None
    run_plans(only_or_exit(plans, only), dry_run, ex, cell_file)


def stage_names_or_exit(force: list[str] | None, only: list[str] | None) -> None:
    """Exit with one line if --force or --only names a kind of stage there is not."""
    from insertionctl.pipeline import STAGE_KINDS

    for option, names in (("--force", force), ("--only", only)):
        unknown = [f for f in (names or []) if f.split(":")[0] not in STAGE_KINDS]
        if unknown:
            err.print(f"{option}: unknown stage {unknown[0]!r} (collect, train, eval or eval:POLICY)", style="red")
            raise typer.Exit(EXIT_SPEC)


def only_or_exit(plans, only: list[str] | None):
    """`plans` cut to the stages `--only` names and what they read; exits if one names no
    stage of any plan."""
    from insertionctl.pipeline import only_stages

    if not only:
        return plans
    for name in only:
        if not any(s.name == name or s.kind == name for _, stages in plans for s in stages):
            known = sorted({s.name for _, stages in plans for s in stages})
            err.print(f"--only: no stage {name!r} in the plan ({', '.join(known)})", style="red")
            raise typer.Exit(EXIT_SPEC)
    return [(target, only_stages(stages, set(only))) for target, stages in plans]


def run_plans(plans, dry_run: bool, ex, cell_file) -> list:
    """Print every plan, then (unless a dry run) run their stale stages: one after another
    here, at once with Ray. [(target, rows)] of what ran; exits as `run` does on a failure
    or Ctrl-C. `run` and `experiment` both run through here."""
    from rich.table import Table

    from insertionctl.pipeline import execute

    for target, stages in plans:
        seed = "" if target.seed is None else f", seed {target.seed}"
        t = Table(title=f"plan: {target.spec.name} with recipe {target.recipe.name}{seed} in {target.folder}")
        for col in ("stage", "status", "key", "folder"):
            t.add_column(col)
        for s in stages:
            t.add_row(s.name, s.status, s.key, str(s.folder))
        out.print(t)
    if dry_run:
        return []
    connect_or_exit(ex)

    def progress_factory(label, total):
        return stage_progress(label, total, err, remaining=False)

    done = []
    try:
        if ex.is_ray:
            done = _run_on_cluster(plans, cell_file, ex)
        for target, stages in ([] if ex.is_ray else plans):
            with folder_lock(target.folder):
                done.append((target, execute(target.spec, target.recipe, stages, out, progress_factory, cell_file, ex)))
    except InsertionctlError as e:  # what a stage finds wrong in its inputs, a busy folder, an unreachable cell
        _fail(e)
    except KeyboardInterrupt:
        err.print("interrupted: finished stages are kept; re-run the same command to continue", style="yellow")
        raise typer.Exit(EXIT_INTERRUPTED) from None
    for target, rows in done:
        head = "" if len(done) == 1 else f"{target.folder}: "
        out.print(head + " | ".join(f"{row['stage']} {row['status']} {row['seconds']:.0f} s" for row in rows))
        for row in rows:
            s = row.get("summary")
            if s is None and row["status"] == "reused":
                try:
                    s = json.loads((RunLayout(target.folder).eval(row["stage"].split(":")[1]) / "summary.json").read_text()) \
                        if row["stage"].startswith("eval:") else None
                except (OSError, json.JSONDecodeError):
                    s = None
            if s:
                _print_summary(s, "completed" if "steps" in s else "inserted")
    return done


def _run_on_cluster(plans, cell_file, ex):
    """Every plan's stages at once on the Ray cluster, each target's folder held throughout."""
    import contextlib

    from insertionctl.progress import SharedProgress
    from insertionctl.run_graph import execute_all

    with contextlib.ExitStack() as held, SharedProgress(err) as bars:
        for target, _ in plans:
            held.enter_context(folder_lock(target.folder))
        return execute_all(plans, out, bars.stage, cell_file, ex)
