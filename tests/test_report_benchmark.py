"""The benchmark report (Fig. 5 analogue): run folders of two tasks and two training seeds,
made with the writers the pipeline uses, read back into benchmark.md and benchmark.png."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from typer.testing import CliRunner

from insertionctl.cli import app
from insertionctl.evaluate import benchmark
from insertionctl.evaluate.benchmark import read_validation
from insertionctl.evaluate.report import find_summaries, write_summary
from insertionctl.files import write_json
from insertionctl.learn.recipe import load_recipe, resolve_recipe
from insertionctl.pipeline import plan, run_targets
from insertionctl.spec import load_task, resolve_task

runner = CliRunner()
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def trial_rows(successes: int, trials: int, time_s: float, peak_n: float, contact_n: float | None) -> list[dict]:
    """Trials as `run_trials` writes them; every trial alike, so each mean is the value given."""
    contact_s = 0.0 if contact_n is None else 0.6  # the oracle's trials carry no contact statistics
    return [{"success": i < successes, "time_s": time_s, "peak_force_n": peak_n,
             "mean_contact_force_n": contact_n or 0.0, "contact_s": contact_s, "error": None} for i in range(trials)]


def validation(delta: dict, baseline: dict) -> dict:
    axes = ("x", "y", "z", "rx", "ry", "rz")
    return {"samples": 60, "step": 600, "delta": dict(zip(axes, delta)), "delta_mean_baseline": dict(zip(axes, baseline)),
            "units": dict(zip(axes, ("mm", "mm", "mm", "deg", "deg", "deg")))}


# task, seed, policy -> (successes of 200, mean time s, mean peak force N, mean contact force N)
EVALS = {
    ("usb", 0, "delta"): (198, 1.84, 6.2, 2.1),
    ("usb", 1, "delta"): (195, 1.91, 6.6, 2.3),  # exactly 97.5%: meets the target
    ("usb", 0, "spiral"): (181, 4.70, 24.3, 9.8),
    ("usb", 1, "spiral"): (181, 4.70, 24.3, 9.8),
    ("usb", 0, "oracle"): (200, 1.12, 3.1, None),
    ("usb", 1, "oracle"): (200, 1.12, 3.1, None),
    ("ac_2pin", 0, "delta"): (190, 2.35, 8.8, 3.0),
    ("ac_2pin", 1, "delta"): (199, 2.20, 8.1, 2.9),
}
VALIDATION = {
    ("usb", 0): validation((0.41, 0.37, 0.22, 0.9, 0.8, 1.6), (3.9, 4.1, 1.2, 2.4, 2.2, 8.7)),
    ("usb", 1): validation((0.45, 0.40, 0.25, 1.0, 0.9, 1.8), (3.9, 4.0, 1.2, 2.4, 2.3, 8.6)),
    ("ac_2pin", 0): validation((0.62, 0.55, 0.30, 1.1, 1.0, 2.4), (4.2, 3.8, 1.3, 2.5, 2.4, 9.1)),
    # ac_2pin seed 1: no validation.json (its train folder holds none)
}


def make_benchmark(root: Path, evals=EVALS, validations=VALIDATION) -> Path:
    recipe = load_recipe(resolve_recipe("benchmark"))
    for (task, seed, policy), (k, time_s, peak, contact) in evals.items():
        folder = root / task / f"seed{seed}" / "eval" / policy
        write_summary(folder, {"task": task, "policy": policy, "seed": 0}, trial_rows(k, 200, time_s, peak, contact))
        r = dataclasses.replace(recipe, train=dataclasses.replace(recipe.train, seed=seed))
        write_json(folder / "recipe.json", r.as_dict())  # as `pipeline._mark_done` leaves it
    for (task, seed), v in validations.items():
        write_json(root / task / f"seed{seed}" / "train" / "validation.json", v)
    return root


def row_of(table: str, task: str) -> list[str]:
    line = next(line for line in table.splitlines() if line.startswith(f"| {task} |"))
    return [c.strip() for c in line.strip("|").split("|")]


def test_benchmark_table_numbers(tmp_path):
    b = benchmark.build(find_summaries([make_benchmark(tmp_path / "bench")]))
    assert b.tasks == ["ac_2pin", "usb"] and b.seeds == [0, 1]
    table = benchmark.results_table(b)
    head = row_of(table, "task")
    usb, ac = dict(zip(head, row_of(table, "usb"))), dict(zip(head, row_of(table, "ac_2pin")))
    # Wilson 95% intervals: 195/200 is 94.28-98.93% (test_eval checks the closed form)
    assert usb["seed 1: success [95% CI]"] == "195/200 (97.5%) [94.3-98.9%]"
    assert usb["seed 0: success [95% CI]"] == "198/200 (99.0%) [96.4-99.7%]"
    assert usb["seed 0: time (s)"] == "1.84" and usb["seed 1: peak force (N)"] == "6.6"
    assert usb["seed 0: contact force (N)"] == "2.1"
    assert usb["spiral: success [95% CI]"].startswith("181/200 (90.5%)") and usb["spiral: peak force (N)"] == "24.3"
    assert usb["oracle: time (s)"] == "1.12" and usb["oracle: peak force (N)"] == "3.1"
    assert usb["meets target"] == "yes"
    assert usb["peak force learned / spiral"] == f"{6.4 / 24.3:.2f}" == "0.26"
    # ac_2pin: seed 0 misses 97.5%, so the task does whatever seed 1 does; no baselines ran
    assert ac["meets target"] == "no" and ac["seed 0: success [95% CI]"].startswith("190/200 (95.0%)")
    for col in ("spiral: success [95% CI]", "spiral: peak force (N)", "oracle: time (s)", "oracle: peak force (N)",
                "peak force learned / spiral"):
        assert ac[col] == "-", col
    assert usb["policy"] == ac["policy"] == "delta"
    lines = benchmark.target_lines(b)
    assert "target (learned success >= 97.5% on every seed): 1 of 2." in lines
    assert "1/3 of the spiral search's: 1 of 1 with a spiral run." in lines


def test_time_table_splits_the_successes_time_into_free_space_and_contact(tmp_path):
    import json

    root = make_benchmark(tmp_path / "bench")

    def trials(policy, rows):
        (root / "usb" / "seed0" / "eval" / policy / "trials.jsonl").write_text(
            "".join(json.dumps({"success": ok, "time_s": t, "contact_s": c}) + "\n" for ok, t, c in rows))

    # a failure's time is not a success's: the 10 s timeout stays out of every mean
    trials("delta", [(True, 2.0, 0.5), (True, 3.0, 1.5), (False, 10.0, 9.0)])
    trials("oracle", [(True, 1.25, 0.25), (True, 1.25, None)])  # an oracle trial may carry no contact time
    table = benchmark.time_table(benchmark.build(find_summaries([root])))
    head = row_of(table, "task")
    usb = [dict(zip(head, c)) for c in (line.strip("|").split("|") for line in table.splitlines())
           if c[0].strip() == "usb"]
    assert [{k: v.strip() for k, v in row.items()} for row in usb] == [
        {"task": "usb", "seed": "0", "learned: time (s)": "2.50", "free space (s)": "1.50", "in contact (s)": "1.00",
         "oracle: time (s)": "1.25", "oracle: in contact (s)": "0.12", "learned / oracle": "2.00",
         "paper's slowest (s)": "1.54"},
        # seed 1's trials were not kept: its row says so rather than borrowing seed 0's
        {"task": "usb", "seed": "1", "learned: time (s)": "-", "free space (s)": "-", "in contact (s)": "-",
         "oracle: time (s)": "1.25", "oracle: in contact (s)": "0.12", "learned / oracle": "-",
         "paper's slowest (s)": "1.54"}]


def test_benchmark_validation_table(tmp_path):
    b = benchmark.build(find_summaries([make_benchmark(tmp_path / "bench")]))
    table = benchmark.validation_table(b)
    assert table.splitlines()[0] == ("| task | seed | held-out samples | x (mm): net / mean | y (mm): net / mean | "
                                     "z (mm): net / mean | rx (deg): net / mean | ry (deg): net / mean | "
                                     "rz (deg): net / mean |")
    assert "| usb | 0 | 60 | 0.41 / 3.90 | 0.37 / 4.10 | 0.22 / 1.20 | 0.90 / 2.40 | 0.80 / 2.20 | 1.60 / 8.70 |" in table
    assert "| ac_2pin | 1 | - | - | - | - | - | - | - |" in table


def test_a_missing_learned_seed_leaves_the_target_open(tmp_path):
    evals = {k: v for k, v in EVALS.items() if k != ("usb", 1, "delta")}
    b = benchmark.build(find_summaries([make_benchmark(tmp_path / "bench", evals)]))
    usb = row_of(benchmark.results_table(b), "usb")
    assert usb[-2] == "-"  # seed 0 meets it, seed 1 has no run yet
    assert usb[6:10] == ["-", "-", "-", "-"]  # the seed 1 group
    assert usb[-1] == f"{6.2 / 24.3:.2f}"  # the seeds that ran
    assert "every seed): 0 of 2." in benchmark.target_lines(b)


def test_run_command_from_the_folders(tmp_path):
    b = benchmark.build(find_summaries([make_benchmark(tmp_path / "bench")]))
    assert benchmark.run_command(b) == (
        f"insertionctl run tasks/ac_2pin.yaml tasks/usb.yaml --seeds 0,1 --recipe benchmark --out {tmp_path / 'bench'}", True)
    b.shipped_tasks = ["ac_2pin", "usb"]
    assert benchmark.run_command(b)[0].startswith("insertionctl run tasks/*.yaml --seeds 0,1")
    b.shipped_tasks, b.tasks = [], ["usb", "xt60"]  # a held-out connector is not under tasks/
    assert benchmark.run_command(b)[0].startswith("insertionctl run tasks/usb.yaml xt60.yaml --seeds")


def test_report_cli_writes_benchmark_md_and_png(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    make_benchmark(Path("runs/bench"))
    result = runner.invoke(app, ["report", "runs/bench", "--out", "rep"])
    assert result.exit_code == 0, result.output
    assert "wrote rep/benchmark.md, benchmark.png" in result.stdout
    md = (tmp_path / "rep" / "benchmark.md").read_text()
    assert "Regenerate this file: `insertionctl report runs/bench --out rep`" in md
    assert "Runs made by: `insertionctl run tasks/ac_2pin.yaml tasks/usb.yaml --seeds 0,1 --recipe benchmark " \
           "--out runs/bench`" in md
    assert row_of(md, "usb")[-2:] == ["yes", "0.26"] and row_of(md, "ac_2pin")[-2:] == ["no", "-"]
    png = (tmp_path / "rep" / "benchmark.png").read_bytes()
    assert png.startswith(PNG_MAGIC) and len(png) > 20_000
    from PIL import Image

    with Image.open(tmp_path / "rep" / "benchmark.png") as im:
        assert im.format == "PNG" and im.size[0] >= 800 and im.size[1] >= 800
    # today's report stays: one row per task and policy, seeds side by side
    report = (tmp_path / "rep" / "report.md").read_text()
    assert report.count("| usb | delta |") == 2 and (tmp_path / "rep" / "report.png").stat().st_size > 1000
    # the same runs reached twice count once; the report is the same
    again = runner.invoke(app, ["report", "runs/bench", "runs/bench/usb", "--out", "rep2"])
    assert again.exit_code == 0, again.output
    assert row_of((tmp_path / "rep2" / "benchmark.md").read_text(), "usb") == row_of(md, "usb")


def test_one_task_without_seeds_gets_no_benchmark(tmp_path):
    """`run --task usb` (runs/usb/eval/POLICY) and `eval --out e`: today's report only."""
    for policy in ("delta", "oracle"):
        write_summary(tmp_path / "runs" / "usb" / "eval" / policy, {"task": "usb", "policy": policy},
                      trial_rows(197, 200, 1.9, 6.0, 2.0))
    write_summary(tmp_path / "e", {"task": "ac_2pin", "policy": "spiral"}, trial_rows(150, 200, 4.0, 20.0, 8.0))
    assert benchmark.build(find_summaries([tmp_path / "runs", tmp_path / "e"])) is None
    result = runner.invoke(app, ["report", str(tmp_path / "runs"), str(tmp_path / "e"), "--out", str(tmp_path / "rep")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "rep" / "report.md").is_file() and not (tmp_path / "rep" / "benchmark.md").exists()


def test_several_tasks_without_seeds_are_a_benchmark(tmp_path):
    for task in ("usb", "ac_2pin"):
        write_summary(tmp_path / "runs" / task / "eval" / "delta", {"task": task, "policy": "delta"},
                      trial_rows(197, 200, 1.9, 6.0, 2.0))
    b = benchmark.build(find_summaries([tmp_path / "runs"]))
    assert b.seeds == [None] and b.root == tmp_path / "runs"
    table = benchmark.results_table(b)
    assert "learned: success [95% CI]" in table and row_of(table, "usb")[-2] == "yes"
    assert benchmark.run_command(b) == (f"insertionctl run tasks/ac_2pin.yaml tasks/usb.yaml --recipe benchmark "
                                        f"--out {tmp_path / 'runs'}", False)


def test_runs_under_scene_variations_are_reported_but_are_not_benchmark_rows(tmp_path):
    """A robustness study runs the same task, seed and policy under several conditions: each
    gets its own row in report.md, and none is mistaken for a duplicate benchmark run."""
    root = make_benchmark(tmp_path / "bench")
    for name, extra in (("lit", {"conditions": ["lighting"]}),
                        ("matched", {"conditions": ["lighting"], "data_conditions": ["lighting"]})):
        write_summary(tmp_path / name / "usb" / "seed0" / "eval" / "delta", {"task": "usb", "policy": "delta", **extra},
                      trial_rows(150, 200, 2.0, 9.0, 3.0))
    found = find_summaries([root, tmp_path / "lit", tmp_path / "matched"])
    assert benchmark.build(found).learned[("usb", 0)].summary["successes"] == 198
    result = runner.invoke(app, ["report", str(root), str(tmp_path / "lit"), str(tmp_path / "matched"),
                                 "--out", str(tmp_path / "rep")])
    assert result.exit_code == 0, result.output
    report = (tmp_path / "rep" / "report.md").read_text()
    assert "| usb | delta (lighting) | 150/200" in report
    assert "| usb | delta (lighting, data with lighting) | 150/200" in report


@pytest.mark.parametrize("damage, message", [
    ("usb/seed1/eval/spiral/summary.json", "summary.json: not an eval summary"),
    ("usb/seed0/train/validation.json", "validation.json: not a validation report"),
])
def test_corrupt_files_are_one_line_and_exit_2(tmp_path, damage, message):
    root = make_benchmark(tmp_path / "bench")
    (root / damage).write_text('{"task": "usb", ')
    result = runner.invoke(app, ["report", str(root), "--out", str(tmp_path / "rep")])
    assert result.exit_code == 2 and message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.output
    assert not (tmp_path / "rep").exists()  # refused before anything was written


def test_a_folder_without_summaries_is_one_line_and_exit_2(tmp_path):
    (tmp_path / "empty").mkdir()
    result = runner.invoke(app, ["report", str(tmp_path / "empty"), "--out", str(tmp_path / "rep")])
    assert result.exit_code == 2 and "no summary.json" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_benchmark_recipe_shares_the_default_collect_and_train_stages(tmp_path):
    specs = [load_task(resolve_task(n)) for n in ("usb", "ac_2pin")]
    default, bench = (load_recipe(resolve_recipe(n)) for n in ("default", "benchmark"))
    for d, b in zip(run_targets(specs, default, tmp_path, [0, 1]), run_targets(specs, bench, tmp_path, [0, 1])):
        assert d.folder == b.folder
        dk = {s.name: s.key for s in plan(d.spec, d.recipe, d.folder)}
        bs = {s.name: s for s in plan(b.spec, b.recipe, b.folder)}
        assert bs["collect"].key == dk["collect"] and bs["train"].key == dk["train"]
        assert list(bs) == ["collect", "train", "eval:delta", "eval:spiral", "eval:oracle"]
        assert all(bs[f"eval:{p}"].settings["trials"] == 200 for p in ("delta", "spiral", "oracle"))


def test_a_multi_task_network_shows_each_tasks_own_errors():
    pooled = validation((0.5,) * 6, (4.0,) * 6)
    pooled["per_task"] = [{"task": "usb", "samples": 20, "delta": {"x": 0.3}, "delta_mean_baseline": {"x": 3.0}},
                          {"task": "ac_2pin", "samples": 40, "delta": {"x": 0.6}, "delta_mean_baseline": {"x": 4.5}}]
    usb = benchmark.task_validation(pooled, "usb")
    assert usb["samples"] == 20 and usb["delta"] == {"x": 0.3} and usb["delta_mean_baseline"] == {"x": 3.0}
    assert benchmark.task_validation(pooled, "round_peg") is pooled  # not among its tasks: the pooled rows


def stamp(root: Path, commit: str, seconds: float) -> None:
    """stage.json in every stage folder of a benchmark, as `pipeline._mark_done` leaves it."""
    for f in root.rglob("summary.json"):
        (f.parent / "trials.jsonl").write_text('{"success": true}\n')
        for folder in (f.parent, f.parent.parent.parent / "train", f.parent.parent.parent / "collect"):
            write_json(folder / "stage.json", {"stage": folder.name, "seconds": seconds, "key": "k",
                                               "code": {"version": "0.1.0", "commit": commit, "dirty": False}})


def test_records_grow_session_by_session_and_report_like_the_runs(tmp_path):
    from insertionctl.evaluate import records

    usb_only = {k: v for k, v in EVALS.items() if k[0] == "usb"}
    first = make_benchmark(tmp_path / "s1" / "runs" / "bench", usb_only, {k: v for k, v in VALIDATION.items() if k[0] == "usb"})
    stamp(first, "a" * 40, 60.0)
    (first / "usb" / "seed0" / "train" / "checkpoint.pt").write_bytes(b"weights")  # not a record
    kept = tmp_path / "records"
    records.keep(benchmark.benchmark_runs(find_summaries([first])), first, kept, "runs/bench")
    # a later session runs ac_2pin at another commit, and reruns usb seed 1's delta with fewer successes
    later = {k: v for k, v in EVALS.items() if k[0] == "ac_2pin"} | {("usb", 1, "delta"): (150, 2.0, 7.0, 2.5)}
    second = make_benchmark(tmp_path / "s2" / "runs" / "bench", later, {})
    stamp(second, "b" * 40, 30.0)
    records.keep(benchmark.benchmark_runs(find_summaries([second])), second, kept, "runs/bench")

    assert not (kept / "usb" / "seed0" / "train" / "checkpoint.pt").exists()
    assert (kept / "usb" / "seed0" / "eval" / "delta" / "trials.jsonl").is_file()
    b = benchmark.build(find_summaries([kept]))
    assert b.tasks == ["ac_2pin", "usb"] and b.seeds == [0, 1]
    assert b.learned[("usb", 0)].summary["successes"] == 198  # kept from the first session
    assert b.learned[("usb", 1)].summary["successes"] == 150  # replaced by the rerun
    assert b.validation[("usb", 0)]["samples"] == 60
    assert benchmark.run_command(b)[0].endswith("--recipe benchmark --out runs/bench")
    md = benchmark.markdown(b, "insertionctl report records --out rep")
    assert f"kept in {kept}" in md
    prov = md.split("## Where each row was measured")[1]
    assert row_of(prov, "usb")[:3] == ["usb", "0", "aaaaaaa"] and row_of(prov, "ac_2pin")[:3] == ["ac_2pin", "0", "bbbbbbb"]
    usb1 = next(line for line in prov.splitlines() if line.startswith("| usb | 1 |"))
    assert "| bbbbbbb |" in usb1  # the rerun's commit: the delta trials that stand are the rerun's
    # usb: collect, train, delta, spiral, oracle at 60 s on two seeds, less seed 1's delta (30 s);
    # ac_2pin: collect, train, delta at 30 s on two seeds
    assert f"sum to {(60 * 9 + 30 + 30 * 6) / 3600:.1f} h" in prov
    result = runner.invoke(app, ["report", str(kept), "--out", str(tmp_path / "rep")])
    assert result.exit_code == 0, result.output
    assert row_of((tmp_path / "rep" / "benchmark.md").read_text(), "usb")[-2] == "no"  # 150/200 on seed 1


def test_rows_made_under_other_recipes_are_named_row_by_row(tmp_path):
    root = make_benchmark(tmp_path / "bench")
    f = root / "usb" / "seed1" / "eval" / "delta" / "recipe.json"
    f.write_text(f.read_text().replace('"name": "benchmark"', '"name": "supersampled_regrasp"'))
    assert '"supersampled_regrasp"' in f.read_text()
    b = benchmark.build(find_summaries([root]))
    assert b.recipe is None and benchmark.run_command(b) == (
        f"insertionctl run tasks/ac_2pin.yaml tasks/usb.yaml --seeds 0,1 --recipe benchmark --out {root}", False)
    md = benchmark.markdown(b, "insertionctl report bench --out rep")
    assert "not the same in all of them (each row's is in the last table)" in md
    prov = md.split("## Where each row was measured")[1]
    usb1 = next(line for line in prov.splitlines() if line.startswith("| usb | 1 |"))
    assert usb1.split("|")[4].strip() == "supersampled_regrasp"
    assert row_of(prov, "usb")[3] == "benchmark" and row_of(prov, "ac_2pin")[3] == "benchmark"


def test_a_records_marker_that_names_no_runs_is_one_line_and_exit_2(tmp_path):
    root = make_benchmark(tmp_path / "bench")
    (root / "records.json").write_text("[]")
    result = runner.invoke(app, ["report", str(root), "--out", str(tmp_path / "rep")])
    assert result.exit_code == 2 and "records.json: not a records marker" in result.stderr
    assert not (tmp_path / "rep").exists()


KEPT = Path(__file__).resolve().parents[1] / "docs" / "results" / "benchmark" / "records"


@pytest.mark.parametrize("row", sorted(p.parents[1].relative_to(KEPT).as_posix()
                                       for p in KEPT.glob("*/seed*/train/stage.json")))
def test_kept_benchmark_rows_are_still_the_benchmark_recipes_stages(row, tmp_path):
    """The README's rows were made by `run --recipe benchmark`. A new recipe field or key rule
    that silently changed their collect or train keys would make every kept row a network
    that `run` no longer reuses, and the table would no longer be what the command makes."""
    import json

    task, seed = row.split("/")
    target = run_targets([load_task(resolve_task(task))], load_recipe(resolve_recipe("benchmark")), tmp_path,
                         [int(seed.removeprefix("seed"))])[0]
    keys = {s.name: s.key for s in plan(target.spec, target.recipe, target.folder)}
    for stage in ("collect", "train"):
        assert keys[stage] == json.loads((KEPT / row / stage / "stage.json").read_text())["key"], stage


def test_a_baseline_copied_from_another_seed_costs_nothing_in_the_stage_times(tmp_path):
    import json

    root = make_benchmark(tmp_path / "bench", {k: v for k, v in EVALS.items() if k[0] == "usb"})
    stamp(root, "a" * 40, 60.0)
    for policy in ("spiral", "oracle"):  # as `run` leaves a baseline it copied from seed 0
        f = root / "usb" / "seed1" / "eval" / policy / "stage.json"
        f.write_text(json.dumps({**json.loads(f.read_text()), "copied_from": f"bench/usb/seed0/eval/{policy}"}))
    prov = benchmark.markdown(benchmark.build(find_summaries([root])), "r").split("## Where each row was measured")[1]
    assert row_of(prov, "usb")[-2:] == ["60", "60"]
    usb1 = next(line for line in prov.splitlines() if line.startswith("| usb | 1 |"))
    assert [c.strip() for c in usb1.strip("|").split("|")][-2:] == ["copied", "copied"]
    assert f"sum to {60 * 8 / 3600:.1f} h" in prov  # collect, train, delta at both seeds; each baseline once


def test_a_network_that_held_nothing_out_reports_no_held_out_errors(tmp_path):
    """Too few labeled iterations to hold one out (val_fraction 0.1 of 1-5 iterations rounds to
    none): the trainer's validation.json names only its step, and the report shows no errors
    for it rather than refusing the whole folder."""
    root = make_benchmark(tmp_path / "bench")
    (root / "usb" / "seed0" / "train" / "validation.json").write_text('{"step": 600}')
    assert read_validation(root / "usb" / "seed0") is None
    result = runner.invoke(app, ["report", str(root), "--out", str(tmp_path / "rep")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "rep" / "report.md").is_file()


def test_bench_benchmark_keeps_only_the_tasks_and_seeds_it_is_given(tmp_path):
    """bench/benchmark.py --records with --tasks and --seeds: the run folder may hold other
    runs (a network retrained later), and those must not replace what the records keep."""
    import os
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    kept = make_benchmark(tmp_path / "records")
    runs = make_benchmark(tmp_path / "runs", {("usb", 0, "spiral"): (150, 4.0, 20.0, 8.0),
                                              ("usb", 1, "delta"): (100, 2.0, 7.0, 2.5),
                                              ("ac_2pin", 0, "delta"): (120, 2.0, 7.0, 2.5)}, {})
    r = subprocess.run([sys.executable, str(root / "bench" / "benchmark.py"), "--tasks", "usb", "--seeds", "0",
                        "--out", str(runs), "--records", str(kept), "--report", str(tmp_path / "rep"), "--skip-run"],
                       capture_output=True, text=True, cwd=root, env={**os.environ, "PYTHONPATH": str(root)})
    assert r.returncode == 0, r.stderr
    b = benchmark.build(find_summaries([kept]))
    assert b.spiral["usb"].summary["successes"] == 150  # usb seed 0: replaced
    assert b.learned[("usb", 1)].summary["successes"] == EVALS[("usb", 1, "delta")][0]  # another seed: kept
    assert b.learned[("ac_2pin", 0)].summary["successes"] == EVALS[("ac_2pin", 0, "delta")][0]  # another task: kept
