"""Real interruptions through the CLI: a folder another process holds is refused and left as it
was, and a SIGKILLed `eval` or `train` resumed by the same command ends where a clean run ends.

Every command here runs as its own OS process (`python -m insertionctl ...`); the lock holder is
another one. Nothing is mocked, so a lock, a journal or a checkpoint that only works in-process
fails these tests.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from insertionctl.collect.runner import CollectSettings, collect
from insertionctl.evaluate.trials import read_trials
from insertionctl.robot.camera_rig import CameraConfig
from insertionctl.backend import SimConfig
from insertionctl.spec import load_task, resolve_task

CLI = [sys.executable, "-m", "insertionctl"]
IMAGE = 32
TIMEOUT = 300  # s, for one CLI command: generous for a busy 2-core machine, but bounded
EXIT_BUSY, EXIT_OK = 75, 0

# training, small enough for a few seconds on one CPU thread; `threads: 1` also makes two runs
# numerically comparable. All three loss terms stay on, so a resume must restore everything
# they use (both encoders, the optimiser, the numpy and torch generators).
TRAIN = """\
name: tiny_train
train: {image_size: 32, batch_size: 8, steps: 2, eval_every: 1, threads: 1, device: cpu}
"""
# `run` with one cheap evaluation: the oracle needs no network and no cameras (record: 0)
RUN = """\
name: tiny_run
train: {image_size: 32, batch_size: 8, steps: 2, eval_every: 2, threads: 1, device: cpu}
collect: {iterations: 2, unlabeled: 3, workers: 1, image_size: 32}
eval: {policies: [oracle], trials: 1, record: 0}
"""


# ------------------------------------------------------------------ helpers
def _run(cmd: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT, cwd=cwd)


def _tree(folder: Path) -> dict[str, bytes]:
    """Every file under `folder`, relative path -> contents."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _kill(proc: subprocess.Popen) -> None:
    """SIGKILL `proc` and anything it started (it leads its own session), then reap it."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    proc.wait(timeout=60)


def kill_when(cmd: list[str], ready, what: str, cwd: Path, timeout: float = TIMEOUT) -> None:
    """Start `cmd`, wait until `ready()` (a check of the filesystem) is true, then SIGKILL it.
    Fails if the command ends before that (it must be killed mid-work) or `timeout` passes."""
    signal_when(cmd, ready, what, cwd, signal.SIGKILL, timeout)


def signal_when(cmd: list[str], ready, what: str, cwd: Path, sig: int, timeout: float = TIMEOUT,
                logs: Path | None = None) -> str:
    """As `kill_when`, sending `sig` to the command's whole process group, as a terminal's
    Ctrl-C does (SIGINT reaches the workers too). Returns the command's output, which is
    logged in `logs` (default `cwd`)."""
    log = (logs or cwd) / f"killed_{time.monotonic_ns()}.log"
    with open(log, "w") as out:
        # SIGINT's default disposition whatever this runner inherited (started in the background
        # of a shell without job control, it ignores SIGINT, and so would the command)
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, cwd=cwd, start_new_session=True,
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        try:
            deadline = time.monotonic() + timeout
            while not ready():
                if proc.poll() is not None:
                    pytest.fail(f"{cmd[3]} exited {proc.returncode} before {what}; output:\n{log.read_text()[-2000:]}")
                if time.monotonic() > deadline:
                    pytest.fail(f"{cmd[3]}: {what} did not happen within {timeout} s")
                time.sleep(0.01)
            if sig != signal.SIGKILL:
                os.killpg(proc.pid, sig)
                proc.wait(timeout=TIMEOUT)
        finally:
            _kill(proc)
    if sig != signal.SIGKILL:
        return log.read_text()
    # not 0: the command was still working when it was killed (one that had already finished
    # would make this test prove nothing)
    assert proc.returncode == -signal.SIGKILL, f"{cmd[3]} finished before it was killed:\n{log.read_text()[-2000:]}"
    return log.read_text()


def _same(a, b) -> bool:
    """Equal, NaN equal to NaN (json writes a NaN as NaN and reads it back as a float nan)."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


def _differing(a: dict, b: dict, skip=()) -> list[str]:
    return sorted(k for k in a.keys() | b.keys() if k not in skip and not _same(a.get(k), b.get(k)))


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def spec():
    return load_task(resolve_task("square_peg"))


@pytest.fixture(scope="module")
def dataset(spec, tmp_path_factory) -> Path:
    """A real square_peg collection (the folder), made as `collect --image-size 32 --iterations 6
    --unlabeled 10 --seed 0` would make it."""
    out = tmp_path_factory.mktemp("dataset")
    collect(spec, out, CollectSettings(6, 10, seed=0, workers=1, cell=SimConfig(cameras=CameraConfig(size=IMAGE))))
    return out


@pytest.fixture(scope="module")
def recipes(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("recipes")
    paths = {}
    # train_every2: the training the kill test interrupts, checkpointing every second step
    for name, text in (("train", TRAIN), ("train_every2", TRAIN.replace("eval_every: 1", "eval_every: 2")),
                       ("run", RUN)):
        paths[name] = folder / f"{name}.yaml"
        paths[name].write_text(text)
    return paths


def _train_cmd(dataset: Path, out: Path, recipe: Path, *extra: str) -> list[str]:
    return CLI + ["train", "--task", "square_peg", "--dataset", str(dataset / "dataset.h5"), "--out", str(out),
                  "--recipe", str(recipe), *extra]


def _partial_checkpoint(recipe_path: Path, dataset: Path, out: Path) -> None:
    """`out/checkpoint.pt` after 1 of the recipe's 2 steps, as a run killed there leaves it:
    the train command resumes it (and would overwrite it)."""
    import torch

    from insertionctl.learn.recipe import load_recipe
    from insertionctl.learn.trainer import Trainer

    threads = torch.get_num_threads()
    try:
        trainer = Trainer(load_recipe(recipe_path), [dataset / "dataset.h5"], out)
        trainer.train_step()
        trainer.save()
    finally:
        torch.set_num_threads(threads)  # Trainer set the recipe's 1 for this whole process


# ------------------------------------------------------------------ a folder another process holds
@pytest.mark.parametrize("command", ["collect", "train", "train --restart", "run"])
def test_a_folder_another_process_holds_is_refused_untouched_then_usable_once_it_is_killed(
        command, dataset, recipes, tmp_path):
    """Each command, refused with exit 75 and one line naming the folder and the holder's pid,
    changes no byte of what the folder holds; once the holder is SIGKILLed (never released)
    the kernel frees the lock and the same command goes through."""
    folder = tmp_path / command.replace(" --", "_")
    if command == "collect":
        # a finished collection with more iterations: this command would re-assemble its
        # dataset.h5 for 2 iterations and 3 unlabeled samples, reusing the shards
        shutil.copytree(dataset, folder)
        cmd = CLI + ["collect", "--task", "square_peg", "--out", str(folder), "--image-size", str(IMAGE),
                     "--iterations", "2", "--unlabeled", "3"]
    elif command.startswith("train"):
        # a training killed after step 1 of 2: this command would resume it (or, with
        # --restart, start over) and overwrite it
        _partial_checkpoint(recipes["train"], dataset, folder)
        cmd = _train_cmd(dataset, folder, recipes["train"], "--steps", "2", *command.split()[1:])
    else:
        # a stage folder without its stage.json: `run` would delete it and collect again
        shutil.copytree(dataset, folder / "collect")
        cmd = CLI + ["run", "--task", "square_peg", "--recipe", str(recipes["run"]), "--out", str(folder)]
    # a real second process holds the folder, as a concurrent `insertionctl` would
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys\nfrom insertionctl.files import folder_lock\n"
         f"with folder_lock({str(folder)!r}):\n    print('held', flush=True)\n    sys.stdin.read()"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        before = _tree(folder)
        refused = _run(cmd, tmp_path)
        assert refused.returncode == EXIT_BUSY, refused.stderr[-2000:]
        lines = [line for line in refused.stderr.splitlines() if line.strip()]
        assert len(lines) == 1, refused.stderr[-2000:]
        assert str(folder) in lines[0] and f"(pid {holder.pid})" in lines[0], lines[0]
        after = _tree(folder)
        assert after.keys() == before.keys(), sorted(after.keys() ^ before.keys())
        assert [k for k in before if after[k] != before[k]] == []
    finally:
        _kill(holder)  # SIGKILL, not a release
    assert holder.returncode == -signal.SIGKILL
    done = _run(cmd, tmp_path)
    assert done.returncode == EXIT_OK, done.stderr[-2000:]
    if command == "collect":
        assert "wrote" in done.stdout and (folder / "dataset.h5").read_bytes() != before["dataset.h5"]
    elif command == "train":
        assert "resumed at step 1" in done.stdout, done.stdout
    elif command == "train --restart":
        assert "trained square_peg: 2 steps (2 this run" in done.stdout, done.stdout
    else:
        assert json.loads((folder / "eval" / "oracle" / "summary.json").read_text())["trials"] == 1


# ------------------------------------------------------------------ SIGKILL, then the same command resumes
TRIALS = 4


def _complete_lines(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def test_eval_sigkilled_then_resumed_equals_a_clean_run(tmp_path):
    def cmd(out):
        return CLI + ["eval", "--task", "square_peg", "--policy", "oracle", "--trials", str(TRIALS), "--seed", "5",
                      "--out", str(out)]

    a, b = tmp_path / "A", tmp_path / "B"
    clean = _run(cmd(a), tmp_path)
    assert clean.returncode == EXIT_OK, clean.stderr[-2000:]
    kill_when(cmd(b), lambda: _complete_lines(b / "trials.jsonl") >= 1, "its first trial was written", tmp_path)
    kept = _complete_lines(b / "trials.jsonl")
    assert 1 <= kept < TRIALS and not (b / "summary.json").exists()
    # Two things added to what the killed run left, both as a resume must take them:
    # - a mark on each kept row: a rerun from trial 0 gives the same rows (the trials are
    #   deterministic), so only a mark the rerun cannot know shows the kept ones were kept
    # - a torn last line: SIGKILL lands between appends (each one write of a whole line),
    #   while a kill in the middle of one leaves this, which the resume must drop
    left = read_trials(b / "trials.jsonl")
    assert len(left) == kept
    (b / "trials.jsonl").write_text("".join(json.dumps({**r, "kept": True}) + "\n" for r in left)
                                    + f'{{"trial": {kept}, "policy": "oracle", "succ')
    resumed = _run(cmd(b), tmp_path)
    assert resumed.returncode == EXIT_OK, resumed.stderr[-2000:]
    rows_a, rows_b = read_trials(a / "trials.jsonl"), read_trials(b / "trials.jsonl")
    assert len(rows_b) == len(rows_a) == TRIALS
    assert _complete_lines(b / "trials.jsonl") == TRIALS  # the torn line is gone, not just skipped
    assert [r.get("kept", False) for r in rows_b] == [True] * kept + [False] * (TRIALS - kept)
    # every field: the trial's times are simulated seconds, not the wall clock
    for i, (ra, rb) in enumerate(zip(rows_a, rows_b)):
        assert ra["trial"] == rb["trial"] == i
        assert _differing(ra, rb, skip={"kept"}) == [], f"trial {i}"
    sa, sb = (json.loads((x / "summary.json").read_text()) for x in (a, b))
    assert (sb["trials"], sb["successes"], sb["errors"]) == (sa["trials"], sa["successes"], sa["errors"]) == \
        (TRIALS, TRIALS, 0)
    assert _differing(sa, sb, skip={"wall_s"}) == []  # wall_s: how long this process ran, by the clock
    # fresh (the default): every trial its own grasp draw, so four trials see four grasps;
    # apart by more than 1 um / 1 urad, since a carried grasp's float noise alone makes them
    # distinct (the draws are +-0.2 mm, +-1 deg)
    grips = [r["start_grip"] for r in rows_a]
    assert len({tuple(g) for g in grips}) == TRIALS
    assert min(max(abs(x - y) for x, y in zip(g, h)) for i, g in enumerate(grips) for h in grips[i + 1:]) > 1e-6


def test_train_sigkilled_then_resumed_equals_a_clean_run(dataset, recipes, tmp_path):
    import torch

    from insertionctl.learn.checkpoint import load_checkpoint

    steps = 3  # checkpoints at 2 and 3 (eval_every 2, and the last step): the kill comes between
    a, b = tmp_path / "A", tmp_path / "B"

    def cmd(out):
        return _train_cmd(dataset, out, recipes["train_every2"], "--steps", str(steps))

    clean = _run(cmd(a), tmp_path)
    assert clean.returncode == EXIT_OK, clean.stderr[-2000:]
    kill_when(cmd(b), lambda: (b / "checkpoint.pt").exists(), "its first checkpoint", tmp_path)
    kept = load_checkpoint(b)["step"]
    assert 1 <= kept < steps
    resumed = _run(cmd(b), tmp_path)
    assert resumed.returncode == EXIT_OK, resumed.stderr[-2000:]
    # it continued from the checkpoint: a run from step 0 would end with the same weights
    assert f"resumed at step {kept}, {steps - kept} this run" in resumed.stdout, resumed.stdout
    ca, cb = load_checkpoint(a), load_checkpoint(b)
    assert ca["step"] == cb["step"] == steps
    assert ca["model"].keys() == cb["model"].keys()
    far = [k for k in ca["model"] if not torch.allclose(ca["model"][k].double(), cb["model"][k].double(), atol=1e-6)]
    assert far == []


# ------------------------------------------------------------------ `run`, interrupted in each stage
RUN_RESUME = """\
name: run_resume
train: {image_size: 32, batch_size: 8, steps: 8, eval_every: 2, threads: 1, device: cpu}
collect: {iterations: 8, unlabeled: 6, workers: 2, image_size: 32}
eval: {policies: [oracle], trials: 1, record: 0}
"""


def _columns(path: Path) -> dict:
    import h5py

    with h5py.File(path, "r") as f:
        return {k: f["samples"][k][...] for k in f["samples"]}


@pytest.mark.slow
def test_run_interrupted_in_collect_then_in_train_resumes_to_a_clean_run(tmp_path):
    """Ctrl-C in `run` prints one line and exits 130; the next `run` keeps every finished shard
    and the saved checkpoint, and ends with the dataset and the weights a clean run makes."""
    import numpy as np
    import torch

    from insertionctl.learn.checkpoint import load_checkpoint

    recipe = tmp_path / "r.yaml"
    recipe.write_text(RUN_RESUME)
    root = Path(__file__).resolve().parents[1]

    def cmd(out):
        return CLI + ["run", "--task", "square_peg", "--recipe", str(recipe), "--out", str(out)]

    a, b = tmp_path / "A", tmp_path / "B"
    clean = _run(cmd(a), root)
    assert clean.returncode == EXIT_OK, clean.stderr[-2000:]
    shards = b / "collect" / "shards"
    # Ctrl-C while collecting
    text = signal_when(cmd(b), lambda: len(list(shards.glob("labeled_*.npz"))) >= 2, "two shards", root, signal.SIGINT,
                       logs=tmp_path)
    lines = [line for line in text.splitlines() if line.strip() and not line.startswith(("┏", "┃", "┡", "│", "└"))]
    assert lines[-1].startswith("interrupted") and "Traceback" not in text, text[-2000:]
    kept = {p.name: p.stat().st_mtime_ns for p in shards.glob("*.npz")}
    assert len(kept) >= 2 and not (b / "collect" / "stage.json").exists()
    collect_began = json.loads((b / "collect" / "stage.started.json").read_text())["started"]
    collect_worked = max(kept.values()) / 1e9 - collect_began
    # Ctrl-C while training, after its first checkpoint: the collect stage resumed, not redone
    text = signal_when(cmd(b), lambda: (b / "train" / "checkpoint.pt").exists(), "a checkpoint", root, signal.SIGINT,
                       logs=tmp_path)
    assert "Traceback" not in text, text[-2000:]
    assert {p: t for p, t in ((p.name, p.stat().st_mtime_ns) for p in shards.glob("*.npz")) if p in kept} == kept
    assert (b / "collect" / "stage.json").exists() and not (b / "train" / "stage.json").exists()
    step = load_checkpoint(b / "train")["step"]
    assert 2 <= step < 8
    train_worked = (b / "train" / "checkpoint.pt").stat().st_mtime - \
        json.loads((b / "train" / "stage.started.json").read_text())["started"]
    # the plan says what it will do, then the run finishes
    dry = _run(cmd(b) + ["--dry-run"], root)
    status = {line.split("│")[1].strip(): line.split("│")[2].strip() for line in dry.stdout.splitlines()
              if line.startswith("│")}
    assert status == {"collect": "reuse", "train": "resume", "eval:oracle": "run"}, dry.stdout
    done = _run(cmd(b), root)
    assert done.returncode == EXIT_OK, done.stderr[-2000:]
    ca, cb = _columns(a / "collect" / "dataset.h5"), _columns(b / "collect" / "dataset.h5")
    assert ca.keys() == cb.keys() and all(np.array_equal(ca[k], cb[k], equal_nan=True) for k in ca)
    wa, wb = load_checkpoint(a / "train"), load_checkpoint(b / "train")
    assert wa["step"] == wb["step"] == 8
    assert [k for k in wa["model"] if not torch.allclose(wa["model"][k].double(), wb["model"][k].double(), atol=1e-6)] == []
    assert json.loads((b / "eval" / "oracle" / "summary.json").read_text())["successes"] == 1
    # each stage's time is that of both runs that worked on it, not only the one that finished it
    for stage, worked in (("collect", collect_worked), ("train", train_worked)):
        done_json = json.loads((b / stage / "stage.json").read_text())
        assert done_json["runs"] == 2 and done_json["seconds_known"] is True, done_json
        assert done_json["seconds"] > worked > 0, (stage, done_json["seconds"], worked)
    assert "runs" not in json.loads((a / "train" / "stage.json").read_text())  # a clean run says nothing more
