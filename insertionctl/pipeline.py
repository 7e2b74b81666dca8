"""`insertionctl run`: compile a task spec and a recipe into stages, and run the stale ones.

Stages: collect -> train -> eval (one per policy). A recipe listing `tasks` (or with
`hold_out`, every shipped task but the one run) collects each training task in its own
`collect:NAME` stage and trains one network on them all; eval always runs the given task. A stage's key is the content hash of what
it depends on: the resolved spec, its own settings from the recipe, and the keys of the
stages it reads. A finished stage writes `stage.json` with its key last, atomically; a stage
whose folder holds a `stage.json` with the same key is reused, any other is (re-)run. A
stage that began with the same key and was interrupted resumes what it finished, as the
stage command run alone would. A baseline's evaluation (spiral, oracle: no network) that
another training seed's folder has finished with the same key is copied from there. The
stage folder also gets the resolved spec and recipe beside its output.
"""

from __future__ import annotations

import json
import re
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

from insertionctl.code_version import code_version
from insertionctl.executor import Executor
from insertionctl.files import BadInput, folder_lock, write_json
from insertionctl.layout import DATASET, POLICY, RunLayout
from insertionctl.learn.recipe import Recipe, drop_options_at_default
from insertionctl.spec.fingerprint import content_hash, scene_hash, spec_dict, spec_hash
from insertionctl.spec.task import TaskSpec


@dataclass
class Stage:
    name: str  # collect, train, eval:delta, ...
    folder: Path
    settings: dict
    needs: list[str] = field(default_factory=list)
    key: str = ""
    # reuse | run | resume (an interrupted run of the same key) | stale | forced | recalibrate (a
    # finished train stage that differs only in train.calibrate: its weights stay, its offsets are redone)
    # | copy (a baseline another training seed's folder has finished with this key: copied, not run)
    status: str = ""
    spec: TaskSpec | None = None  # the task a collect stage collects, or an eval stage runs under (default: the run's)
    source: Path | None = None  # with status copy: the finished folder it copies
    run_dir: Path | None = None  # the run's folder (runs/TASK/seedS), where other seeds are looked for

    @property
    def kind(self) -> str:
        """collect, train or eval (a key of STAGE_KINDS)."""
        return self.name.split(":")[0]

    def done_key(self) -> str | None:
        return _read_key(self.folder / "stage.json")

    def started_key(self) -> str | None:
        """The key of the run that began this stage here and has not finished it yet."""
        return _read_key(self.folder / STARTED)


STARTED = "stage.started.json"  # written when a stage begins: an unfinished run's inputs


def _read_key(path: Path) -> str | None:
    try:
        return json.loads(path.read_text()).get("key")
    except (OSError, json.JSONDecodeError, AttributeError):
        return None


def training_tasks(spec: TaskSpec, recipe: Recipe) -> list[TaskSpec]:
    """The tasks whose data trains the network: the recipe's list (or, with `hold_out`, every
    shipped task) without the run's task when held out; just the run's task by default."""
    from insertionctl.spec.loader import load_task
    from insertionctl.spec.registry import list_tasks, resolve_task

    if not recipe.tasks and not recipe.hold_out:
        return [spec]
    names = list(recipe.tasks) or [p.stem for p in list_tasks()]
    if recipe.hold_out:
        names = [n for n in names if n != spec.name]
        if not names:
            raise BadInput(f"recipe {recipe.name}: hold_out leaves no task to train on")
    return [spec if n == spec.name else with_recipe_collection(load_task(resolve_task(n)), recipe) for n in names]


def with_recipe_collection(spec: TaskSpec, recipe: Recipe) -> TaskSpec:
    """`spec` as the recipe collects it: its `collect.regrasp`, where set, replaces the task's."""
    from insertionctl.spec.task import with_regrasp

    return with_regrasp(spec, recipe.collect.regrasp)


@dataclass(frozen=True)
class RunTarget:
    """One task under one training seed, and the folder its stages run in."""

    spec: TaskSpec
    recipe: Recipe  # the run's recipe with this seed
    folder: Path
    seed: int | None  # None: the recipe's own seed


def run_targets(specs: list[TaskSpec], recipe: Recipe, out: Path | None, seeds: list[int] | None = None) -> list[RunTarget]:
    """Every task x training seed of a `run`. One task without `--seeds` runs in `out` (default
    runs/TASK); otherwise each runs in OUT/TASK (default OUT = runs), with /seedS below it
    when seeds are given. A seed replaces the recipe's `train.seed`, which also seeds the
    collection; the evaluation's seed stays, so every network meets the same trials."""
    import dataclasses

    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise BadInput(f"task {dup!r} is given twice")
    if seeds is not None and len(set(seeds)) != len(seeds):
        raise BadInput(f"--seeds: {seeds} repeats a seed")
    if len(specs) == 1 and seeds is None:
        return [RunTarget(with_recipe_collection(specs[0], recipe), recipe, Path(out) if out else RunLayout.for_task(specs[0].name).root, None)]
    targets = []
    for spec in specs:
        spec = with_recipe_collection(spec, recipe)
        for seed in seeds if seeds is not None else [None]:
            r = recipe if seed is None else dataclasses.replace(recipe, train=dataclasses.replace(recipe.train, seed=seed))
            layout = RunLayout.for_task(spec.name, out)
            targets.append(RunTarget(spec, r, layout.root if seed is None else layout.for_seed(seed).root, seed))
    return targets


def plan(spec: TaskSpec, recipe: Recipe, run_dir: Path, force: set[str] = frozenset(), cell=None,
         conditions: tuple[tuple[str, TaskSpec], ...] = ()) -> list[Stage]:
    """The stages of one run on `cell` (a `cellfile.CellFile`; default: the simulated cell).
    `conditions` ((label, spec) pairs, same connector) add an evaluation of each learned policy
    under that spec's evaluation, `eval:POLICY@LABEL`, beside the run's own."""
    from insertionctl.cellfile import cell_key
    from insertionctl.robot.camera_rig import CameraConfig

    c = recipe.collect
    # the camera rig is part of what a collection makes: a dataset from another rig is stale
    rig = {k: v for k, v in asdict(CameraConfig() if cell is None else cell.camera).items()
           if k not in ("size", "supersample")}
    # the rest of the cell only where it is not the default one, so keys from before cell files hold
    other_cell = None if cell is None else cell_key(cell)
    sources = training_tasks(spec, recipe)
    layout = RunLayout(run_dir)
    stages = []
    for source in sources:
        iterations = c.iterations or source.collection.iterations
        unlabeled = source.collection.unlabeled if c.unlabeled is None else c.unlabeled
        single = len(sources) == 1 and source is spec
        stages.append(Stage("collect" if single else f"collect:{source.name}",
                            layout.collect if single else layout.collect_of(source.name),
                            {"iterations": iterations, "unlabeled": unlabeled, "image_size": c.image_size,
                             "supersample": c.supersample, "camera": rig, "seed": recipe.train.seed}, spec=source))
        if other_cell:
            stages[-1].settings["cell"] = other_cell
    train = {"train": asdict(recipe.train), "tasks": [t.name for t in sources]}
    if recipe.init is not None:  # only when set, so that keys from before the option stay valid
        train["init"] = _init_key(recipe)
    stages.append(Stage("train", layout.train, train, [st.name for st in stages]))
    for p in recipe.eval.policies:
        policy = spec.execution.policy if p == "default" else p
        if any(s.name == f"eval:{policy}" for s in stages):
            continue
        needs = ["train"] if policy in ("delta", "relation") else []
        settings = {"policy": policy, "trials": recipe.eval.trials, "seed": recipe.eval.seed, "record": recipe.eval.record}
        if recipe.eval.bounded and needs:  # only when on, so that stage keys from before the option stay valid
            settings["bounded"] = True
        if policy == "spiral":
            from insertionctl.policy.baselines import SPIRAL_LAW

            settings["law"] = SPIRAL_LAW
        for k, off in (("grasp", None), ("regrasp", False), ("insert_only", False)):  # likewise
            if getattr(recipe.eval, k) != off:
                settings[k] = getattr(recipe.eval, k)
        if other_cell:
            settings["cell"] = other_cell
        stages.append(Stage(f"eval:{policy}", layout.eval(policy), settings, needs))
        for label, variant in conditions if needs else ():  # a baseline has no network to test elsewhere
            stages.append(Stage(f"eval:{policy}@{label}", layout.eval(f"{policy}@{label}"), dict(settings), needs,
                                spec=variant))
    keys: dict[str, str] = {}
    stale: set[str] = set()
    for s in stages:
        settings = dict(s.settings)
        for k in ("workers",):
            settings.pop(k, None)
        train_settings = settings.get("train")
        if train_settings:  # how a stage runs (threads, device) does not change what it makes
            settings["train"] = drop_options_at_default({k: v for k, v in train_settings.items()
                                                   if k not in ("device", "threads", "cache_mb")})
        # a stage that reads other stages depends on the run's spec only through them, so a
        # held-out task's edits do not retrain a network that never saw its data
        # and a collect stage only on the scene, so editing how a task is executed or evaluated
        # re-runs its evaluations alone
        if s.kind == "eval":
            own = spec_hash(s.spec or spec)
        else:
            own = scene_hash(s.spec) if s.spec is not None else (None if s.name == "train" else spec_hash(spec))
        needs = [keys[n] for n in s.needs]
        s.key = content_hash({"spec": own, "stage": s.name, "settings": settings, "needs": needs})
        keys[s.name] = s.key
        upstream = any(n in stale for n in s.needs)
        if s.name in force or s.kind in force:
            s.status = "forced"
        elif upstream or s.done_key() != s.key:
            s.status = "stale" if s.done_key() else "resume" if s.started_key() == s.key else "run"
            if s.status == "stale" and not upstream and train_settings is not None and \
                    s.done_key() == content_hash({"spec": own, "stage": s.name, "needs": needs,
                                                  "settings": {**settings, "train": _calibrate_flipped(settings["train"])}}):
                s.status = "recalibrate"  # the same weights: the trainer only redoes the offsets
        else:
            s.status = "reuse"
        s.run_dir = run_dir
        _copy_if_another_seed_has_it(s)
        if s.status != "reuse":
            stale.add(s.name)
    return stages


def only_stages(stages: list[Stage], only: set[str]) -> list[Stage]:
    """The stages `only` names (a stage's name, or every stage of a kind) and the stages they
    read, in plan order: a baseline's evaluation alone, or a network's with its training."""
    by_name = {s.name: s for s in stages}
    keep: set[str] = set()
    todo = [s.name for s in stages if s.name in only or s.kind in only]
    while todo:
        name = todo.pop()
        if name not in keep:
            keep.add(name)
            todo += by_name[name].needs
    return [s for s in stages if s.name in keep]


_SEED_FOLDER = re.compile(r"seed\d+")  # RunLayout.for_seed's folder names


def _copy_if_another_seed_has_it(stage: Stage) -> None:
    """Mark a baseline's evaluation `copy` where another training seed's folder of this run
    (runs/TASK/seedS) has finished it with the same key. A baseline reads no network, so its
    key, and its trials, are the same at every seed; copying saves the whole evaluation.
    Checked when planned and again just before the stage runs, as seed 0's may finish between."""
    run_dir = stage.run_dir
    if stage.status not in ("run", "stale") or stage.kind != "eval" or stage.needs or run_dir is None \
            or not _SEED_FOLDER.fullmatch(run_dir.name):
        return
    try:
        rel = stage.folder.relative_to(run_dir)
    except ValueError:
        return
    for other in sorted(run_dir.parent.glob("seed*")):
        folder = other / rel
        finished = _read_key(folder / "stage.json") == stage.key and not (folder / STARTED).exists()
        if other != run_dir and _SEED_FOLDER.fullmatch(other.name) and finished:
            stage.status, stage.source = "copy", folder
            return


def _calibrate_flipped(train: dict) -> dict:
    """Train settings as keyed, with train.calibrate the other way round."""
    flipped = dict(train)
    if flipped.pop("calibrate", False) is False:
        flipped["calibrate"] = True
    return flipped


def _init_key(recipe: Recipe) -> dict:
    """What a fine-tuning run starts from: the pretrained checkpoint's own training fingerprint
    and step (a retrained base is another start). BadInput, one line, if it cannot be read."""
    from insertionctl.learn.checkpoint import CheckpointError, load_checkpoint

    try:
        ck = load_checkpoint(Path(recipe.init))
    except CheckpointError as e:
        raise BadInput(f"recipe {recipe.name}: train.init: {e}") from None
    return {"fingerprint": ck.get("fingerprint"), "step": ck["step"]}


def _mark_done(stage: Stage, spec: TaskSpec, recipe: Recipe, started: float, extra: dict, earlier: dict) -> None:
    write_json(stage.folder / "resolved_spec.json", spec_dict(spec))
    write_json(stage.folder / "recipe.json", recipe.as_dict())
    # seconds: every run that worked on this stage, so a resumed stage's time is its whole cost
    timing = {"seconds": time.time() - started + earlier["seconds"]}
    if earlier["runs"]:
        timing.update(runs=earlier["runs"] + 1, seconds_known=earlier["known"])
    # the code a stage began with made it; a checkout that moved on while it ran is named too
    code, now = _started_code(stage), code_version()
    stamp = {"code": code or now, **({"code_at_end": now} if code and code != now else {})}
    write_json(stage.folder / "stage.json", {"stage": stage.name, "settings": stage.settings, **timing,
                                              **extra, **stamp, "key": stage.key})
    (stage.folder / STARTED).unlink(missing_ok=True)


def _started_code(stage: Stage) -> dict | None:
    try:
        code = json.loads((stage.folder / STARTED).read_text()).get("code")
    except (OSError, ValueError, AttributeError):
        return None
    return code if isinstance(code, dict) else None


def _earlier_runs(stage: Stage) -> dict:
    """The time the interrupted runs of a resumed stage spent on it, each counted from its
    STARTED record's time to its last write into the folder (so at least what it cost). A
    record from before start times were kept counts as a run of unknown length (known: False)."""
    none = {"seconds": 0.0, "runs": 0, "known": True}
    if stage.status == "recalibrate":  # the training that made its weights is part of its cost
        try:
            done = json.loads((stage.folder / "stage.json").read_text())
        except (OSError, json.JSONDecodeError):
            return none
        return {"seconds": float(done.get("seconds", 0.0)), "runs": int(done.get("runs", 1)),
                "known": bool(done.get("seconds_known", True))}
    if stage.status != "resume":
        return none
    try:
        rec = json.loads((stage.folder / STARTED).read_text())
    except (OSError, json.JSONDecodeError):
        return none
    last = max((p.stat().st_mtime for p in stage.folder.rglob("*") if p.is_file() and p.name != STARTED), default=None)
    known = bool(rec.get("known", True)) and "started" in rec and last is not None
    seconds = float(rec.get("earlier_s", 0.0)) + (max(0.0, last - rec["started"]) if known else 0.0)
    return {"seconds": seconds, "runs": int(rec.get("runs", 1)), "known": known}


def _prepare_folder(stage: Stage, earlier: dict) -> None:
    """Keep what an interrupted run of this very stage left (the stage commands resume it:
    collect from its shards, train from its checkpoint, eval from its trials); anything else
    in the folder was made from other inputs, or is forced, and goes."""
    import shutil

    if stage.folder.exists() and stage.status not in ("resume", "recalibrate"):
        # not from under a `collect`/`train`/`eval` another process runs into this folder
        with folder_lock(stage.folder):
            shutil.rmtree(stage.folder)
    write_json(stage.folder / STARTED, {"stage": stage.name, "key": stage.key, "started": time.time(),
                                         "earlier_s": earlier["seconds"], "runs": earlier["runs"] + 1,
                                         "known": earlier["known"], "code": code_version()})


@dataclass(frozen=True)
class RunContext:
    """What every stage of one run shares."""

    spec: TaskSpec  # the task the run evaluates
    recipe: Recipe
    stages: dict  # name -> Stage, for the folders of the stages a stage reads
    progress: Callable  # (label, total) -> a `progress.stage_progress`-like context manager
    cell: object = None  # cellfile.CellFile, or None: the simulated cell
    executor: Executor = Executor("local", None)  # workers None: the recipe's
    console: object = None  # where a stage's notes go

    def executor_for(self, recipe_workers: int) -> Executor:
        """Where a stage's jobs run: the recipe's worker count locally unless the command gave
        one (a real cell, one arm, takes one); on Ray, the command's count or one per CPU."""
        if self.executor.is_ray or self.executor.workers is not None:
            return self.executor
        real = self.cell is not None and self.cell.backend != "sim"
        return Executor("local", 1 if real else recipe_workers)


def _run_collect(s: Stage, ctx: RunContext) -> dict:
    from insertionctl.backend import SimConfig, cell_config
    from insertionctl.collect.runner import CollectionInterrupted, CollectSettings, collect
    from insertionctl.robot.camera_rig import CameraConfig

    size, supersample = s.settings["image_size"], s.settings["supersample"]
    config = SimConfig(cameras=CameraConfig(**s.settings["camera"], size=size, supersample=supersample)) \
        if ctx.cell is None else cell_config(ctx.cell, size=size, supersample=supersample)
    ex = ctx.executor_for(ctx.recipe.collect.workers)
    cs = CollectSettings(s.settings["iterations"], s.settings["unlabeled"], s.settings["seed"], ex.workers or 1, config,
                         ex)
    with ctx.progress(f"collect {s.spec.name}", None) as bar:
        try:
            summary = collect(s.spec, s.folder, cs, on_start=lambda todo, total: bar.start(todo),
                              on_progress=lambda *a: bar.advance())
        except CollectionInterrupted:
            raise KeyboardInterrupt from None  # its shards are kept; the next run resumes them
    return {"samples": summary.samples, "unstable": summary.unstable}


def _run_train(s: Stage, ctx: RunContext) -> dict:
    from insertionctl.learn.trainer import TrainConfig, prepare_training

    recipe = ctx.recipe
    datasets = tuple(ctx.stages[n].folder / DATASET for n in s.needs)
    config = TrainConfig(recipe, datasets, s.folder, init=recipe.init and Path(recipe.init))
    label = f"train {'+'.join(s.settings['tasks'])}"
    if ctx.executor.is_ray:  # on a cluster node, with the CPUs (and GPU) it declares
        from insertionctl.executor.ray_train import train_on_cluster

        with ctx.progress(label, recipe.train.steps) as bar:
            return {"validation": train_on_cluster(ctx.executor, config, lambda row: bar.update(row["step"]))}
    trainer = prepare_training(config)
    with ctx.progress(label, recipe.train.steps) as bar:
        result = trainer.fit(lambda row: bar.update(row["step"]))
    return {"validation": result.validation}


def _run_eval(s: Stage, ctx: RunContext) -> dict:
    from insertionctl.evaluate.runner import EvalConfig, prepare_evaluation

    policy, ev = s.settings["policy"], ctx.recipe.eval
    spec = s.spec or ctx.spec  # a condition's evaluation runs under its own spec
    ck = ctx.stages["train"].folder if "train" in s.needs else None  # its policy.json (checkpoint.pt before policies)
    config = EvalConfig(spec, policy, s.settings["trials"], s.settings["seed"], s.folder, ck, s.settings["record"],
                        regrasp=ev.regrasp, insert_only=ev.insert_only, grasp=ev.grasp,
                        bounded=s.settings.get("bounded", False), cell=ctx.cell, executor=ctx.executor_for(ev.workers))
    evaluation = prepare_evaluation(config)
    ex = config.executor
    if not evaluation.parallel and (ex.is_ray or (ex.workers or 1) > 1) and ctx.console is not None:
        ctx.console.print(f"eval:{policy}: grasp carry: each trial starts with the grip the last one left, so the "
                          "trials run one after another, here")
    with ctx.progress(f"eval {spec.name} {s.name.split(':', 1)[1]}", s.settings["trials"]) as bar:
        summary = evaluation.run(lambda t: bar.advance())
    return {"summary": summary}


@dataclass(frozen=True)
class StageKind:
    """A kind of stage: how it runs, and the file that holds what it made."""

    name: str
    output: str
    run: Callable[[Stage, RunContext], dict]


STAGE_KINDS = {k.name: k for k in (StageKind("collect", DATASET, _run_collect), StageKind("train", POLICY, _run_train),
                                   StageKind("eval", "summary.json", _run_eval))}


def _copy_finished(s: Stage) -> bool:
    """Copy `s.source` into the stage's folder, through a temporary folder beside it so that
    an interrupted copy leaves no stage.json. False (the stage then runs) if the source changed
    under the copy."""
    import shutil

    tmp = s.folder.with_name(f".{s.folder.name}.copy")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        shutil.copytree(s.source, tmp, ignore=shutil.ignore_patterns(".insertionctl.lock", STARTED))
    except OSError:  # emptied by a run that began there meanwhile (shutil.Error is an OSError)
        shutil.rmtree(tmp, ignore_errors=True)
        return False
    done = tmp / "stage.json"
    if _read_key(done) != s.key or (s.source / STARTED).exists():
        shutil.rmtree(tmp, ignore_errors=True)
        return False
    record = json.loads(done.read_text())
    record["copied_from"] = str(s.source)  # its seconds stay those of the run that made the trials
    write_json(done, record)
    if s.folder.exists():
        with folder_lock(s.folder):
            shutil.rmtree(s.folder)
    tmp.rename(s.folder)
    return True


def run_stage(s: Stage, ctx: RunContext, console, prefix: str = "") -> dict:
    """One stage (reused, or run and marked done); its row for the report."""
    started = time.time()
    if s.status == "reuse":
        return {"stage": s.name, "status": "reused", "seconds": 0.0}
    _copy_if_another_seed_has_it(s)
    if s.status == "copy":
        if _copy_finished(s):
            console.print(f"{prefix}{s.name}: copied from {s.source}")
            return {"stage": s.name, "status": "copied", "seconds": time.time() - started}
        s.status = "run"
    earlier = _earlier_runs(s)
    _prepare_folder(s, earlier)
    extra = STAGE_KINDS[s.kind].run(s, ctx)
    _mark_done(s, s.spec or ctx.spec, ctx.recipe, started, extra, earlier)
    console.print(f"{prefix}{s.name}: done in {time.time() - started:.0f} s")
    return {"stage": s.name, "status": "ran", "seconds": time.time() - started, **extra}


def execute(spec: TaskSpec, recipe: Recipe, stages: list[Stage], console, progress_factory, cell=None,
            executor: Executor = Executor("local", None)) -> list[dict]:
    """Run every stage not marked reuse, in order, on `cell` (as `plan`). Returns one row per
    stage for the report. `progress_factory(label, total)` gives a `progress.stage_progress`-like
    context manager per stage."""
    ctx = RunContext(spec, recipe, {s.name: s for s in stages}, progress_factory, cell, executor, console)
    return [run_stage(s, ctx, console) for s in stages]
