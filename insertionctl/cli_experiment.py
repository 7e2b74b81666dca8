"""`insertionctl experiment NAME`: expand an experiment into runs, run the stale stages, and
write its page and figure."""

from __future__ import annotations

import shlex
from pathlib import Path

import typer

from insertionctl.cli_common import EXECUTOR_HELP, RAY_ADDRESS_HELP, bad, err, fail, out


def experiment(
    name: str = typer.Argument(None, metavar="[NAME]", help="Experiment name (experiments/NAME.yaml) or file; none "
                                                            "lists the shipped ones."),
    small: bool = typer.Option(False, "--small", help="The experiment's small version: fewer sweep values, fewer "
                                                      "trials, a shorter schedule (what CI runs)."),
    task: str = typer.Option(None, "--task", help="Only these of the experiment's tasks, e.g. ac_2pin (a,b for "
                                                  "several)."),
    arm_names: str = typer.Option(None, "--arm", help="Only these of the experiment's named arms (a,b for several)."),
    values: str = typer.Option(None, "--values", help="Only these of the sweep's values, e.g. 20 (a,b for several)."),
    seeds: str = typer.Option(None, "--seeds", help="Training seeds, e.g. 0,1 (default: the experiment's)."),
    out_dir: Path = typer.Option(None, "--out", help="Folder of the arms' runs (default runs/experiments/NAME, "
                                                     "NAME-small with --small)."),
    report_dir: Path = typer.Option(None, "--report", help="Folder for NAME.md and NAME.png (default: --out)."),
    dry_run: bool = typer.Option(False, "--dry-run", help="Print every arm's plan only."),
    report_only: bool = typer.Option(False, "--report-only", help="Run nothing: write the page and figure from the "
                                                                  "evaluations already made, naming those not yet made."),
    force: list[str] = typer.Option(None, "--force", help="Re-run this stage (collect, train, eval) and what follows, "
                                                          "in every arm."),
    only: list[str] = typer.Option(None, "--only", help="As run's --only, in every arm."),
    workers: int = typer.Option(None, "--workers", min=1, help="Workers per collect and eval stage (as run)."),
    executor: str = typer.Option("local", "--executor", help=EXECUTOR_HELP),
    ray_address: str = typer.Option(None, "--ray-address", help=RAY_ADDRESS_HELP),
) -> None:
    """Run an experiment (experiments/*.yaml): every arm as a `run` of its recipe, with the same
    cache and resume, then one Markdown page and one figure from the arms' results."""
    from insertionctl import cli
    from insertionctl.evaluate import experiment_report
    from insertionctl.experiment import (ExperimentError, list_experiments, load_experiment, resolve_experiment,
                                         stray_folders)
    from insertionctl.files import BadInput, check_out_folder
    from insertionctl.pipeline import plan, run_targets, with_recipe_collection
    from insertionctl.spec import SpecError

    if name is None:
        for path in list_experiments():
            try:
                exp = load_experiment(path)
            except ExperimentError as e:
                fail(e)
            out.print(f"{exp.name:<20} {len(exp.arms):>3} runs  {cli._first_sentence(exp.description)}")
        return
    ex = cli.executor_or_exit(executor, workers, ray_address, local_default=None)
    cli.stage_names_or_exit(force, only)
    for given in (out_dir, report_dir):
        if given is not None:
            cli._check(check_out_folder, given)
    try:
        exp = load_experiment(resolve_experiment(name), small, out_dir)
    except ExperimentError as e:
        fail(e)
    seed_list = cli._parse_seeds(seeds) or list(exp.seeds)
    chosen = _listed(task)
    unknown = [t for t in chosen if t not in exp.tasks]
    if unknown:
        bad(f"--task: {unknown[0]!r} is not a task of experiment {exp.name} ({', '.join(exp.tasks)})")
    arms = _listed(arm_names)
    named = list(dict.fromkeys(a.arm for a in exp.arms if a.arm))
    unknown = [a for a in arms if a not in named]
    if unknown:
        bad(f"--arm: {unknown[0]!r} is not an arm of experiment {exp.name} ({', '.join(named) or 'it has no named arms'})")
    swept = list(dict.fromkeys(a.value for a in exp.arms if a.value is not None))
    picked = _listed(values)
    if picked and not swept:
        bad(f"--values: experiment {exp.name} sweeps no field")
    unknown = [v for v in picked if not any(_same_value(v, s) for s in swept)]
    if unknown:
        bad(f"--values: {unknown[0]!r} is not a value of experiment {exp.name}'s {exp.sweep_field} "
            f"({', '.join(map(str, swept))})")
    specs: dict = {}

    def load(task_path: str):
        if task_path not in specs:
            specs[task_path] = cli._load_or_exit(task_path)
        return specs[task_path]

    runs, plans = [], []
    try:
        for arm in exp.arms:
            if (chosen and arm.base_task not in chosen) or (arms and arm.arm not in arms) or \
                    (picked and not any(_same_value(v, arm.value) for v in picked)):
                continue
            spec = load(arm.task)
            conditions = tuple((label, with_recipe_collection(load(path), arm.recipe)) for label, path in arm.conditions)
            for (_, path), (_, variant) in zip(arm.conditions, conditions):
                if variant.name != spec.name:
                    bad(f"{path}: condition task {variant.name!r} is not the arm's task {spec.name!r}")
            for target in run_targets([spec], arm.recipe, arm.folder, seed_list):
                stages = plan(target.spec, target.recipe, target.folder, set(force or []), conditions=conditions)
                plans.append((target, stages))
                # with --report-only, an evaluation the plan would re-run was made from other inputs (an
                # edited recipe or task, a retrained network): it is not this arm's result
                runs.append((arm, target, [s.name.split(":", 1)[1] for s in stages if s.kind == "eval"],
                             {s.name.split(":", 1)[1] for s in stages if s.kind == "eval" and s.status != "reuse"}))
    except (BadInput, SpecError) as e:
        bad(str(e))
    if not report_only:
        cli.run_plans(cli.only_or_exit(plans, only), dry_run, ex, None)
    if dry_run:
        return
    folder = report_dir or (exp.arms[0].folder.parent if exp.arms else Path("."))
    given = (("--task", task), ("--arm", arm_names), ("--values", values), ("--seeds", seeds), ("--out", out_dir),
             ("--report", report_dir))
    command = ["insertionctl", "experiment", name] + (["--small"] if small else []) + \
        [part for flag, value in given if value is not None for part in (flag, str(value))]
    missing: list[str] | None = [] if report_only else None
    try:
        rows = experiment_report.collect_rows(runs, missing)
    except BadInput as e:
        bad(str(e))
    if not rows:
        bad(f"experiment {exp.name}: no evaluation of its arms as they are now has been made yet (run it without "
            "--report-only)")
    strays = stray_folders(exp)
    for f in strays:
        err.print(f"warning: {f}: holds runs, but no arm of {exp.source.name} is named {f.name!r} (renamed or "
                  "removed?): not in the report")
    written = experiment_report.write(exp, rows, folder, shlex.join(command) + (" --report-only" if report_only else ""),
                                      missing or (), strays)
    out.print(experiment_report.table(rows, exp.sweep_label).rstrip())
    err.print("wrote " + ", ".join(map(str, written)))


def _listed(text: str | None) -> list[str]:
    """The names of an a,b option (none when it is not given)."""
    return [part for part in (text or "").split(",") if part]


def _same_value(typed: str, value) -> bool:
    """Whether a value typed on the command line is the sweep's `value` (20 is 20.0)."""
    if typed == str(value):
        return True
    try:
        return float(typed) == float(value)
    except (TypeError, ValueError):
        return False
