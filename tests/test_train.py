"""Training: recipes, checkpoints, relation pairs, resume, and a real end-to-end learning run."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from insertionctl.learn.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from insertionctl.learn.recipe import RecipeError, load_recipe, resolve_recipe
from insertionctl.learn.trainer import Trainer, pick_device, validation_table
from insertionctl.spec import load_task, resolve_task

from conftest import SMALL_IMAGE, small_recipe

CLI = [sys.executable, "-m", "insertionctl"]
IMAGE = SMALL_IMAGE
_recipe = small_recipe


@pytest.fixture(scope="module")
def dataset(square_peg_dataset) -> Path:
    return square_peg_dataset


# the trainer sets torch's global thread count from its recipe
XDIST_GROUP = "trained_square_peg"  # shares the session network with test_policy_learned (conftest)
pytestmark = pytest.mark.usefixtures("restore_torch_threads")


# ------------------------------------------------------------------ recipes
def test_shipped_recipes_load():
    default, paper = load_recipe(resolve_recipe("default")), load_recipe(resolve_recipe("paper"))
    assert default.train.batch_size == paper.train.batch_size == 64
    assert paper.train.steps == 1500 and paper.collect.iterations == 150
    # the paper's contrastive term, erase and random convolution: recipe switches the default turns off
    t, p = default.train, paper.train
    assert (t.loss_weights.contrastive, t.augment_erase, t.augment_random_conv) == (0.0, 0.0, 0.0)
    assert (p.loss_weights.contrastive, p.augment_erase, p.augment_random_conv) == (1.0, 0.5, 0.25)
    assert p.augment_contrastive_rotation_deg == 30.0
    # `compare` must train exactly what `default` trains, or its run folder would not reuse default's
    assert load_recipe(resolve_recipe("compare")).train == t
    # transfer and fine-tuning train the default's terms: with the paper's, yaw (and one-shot) failed
    for name in ("transfer", "finetune"):
        r = load_recipe(resolve_recipe(name)).train
        assert (r.loss_weights, r.augment_erase, r.augment_random_conv) == (t.loss_weights, 0.0, 0.0), name
    # `precise` is the default plus what it measured on square_peg's yaw: anti-aliased images,
    # yaw and z weighted, 1200 steps; nothing else may differ, or its table would not compare
    # (calibration, the default's since its table was made, stays off there so that it holds)
    precise = load_recipe(resolve_recipe("precise"))
    assert precise.train == dataclasses.replace(t, steps=1200, axis_weights=(1.0, 1.0, 2.0, 1.0, 1.0, 8.0),
                                                calibrate=False)
    assert t.calibrate and load_recipe(resolve_recipe("benchmark")).train == t
    # its collection stays the one grasp it was measured on; the default's reads a grasp per iteration
    assert precise.collect == dataclasses.replace(default.collect, regrasp=False)
    assert t.axis_weights == paper.train.axis_weights == (1.0,) * 6
    # every recipe that says it collects as the default does (decisions/0027)
    for name in ("default", "benchmark", "compare", "transfer"):
        c = load_recipe(resolve_recipe(name)).collect
        assert (c.supersample, c.regrasp, c.iterations, c.unlabeled) == (2, True, None, None), name


def test_axis_weights_scale_each_axis_of_the_regression_losses(dataset, tmp_path):
    text = "name: r\ntrain: {axis_weights: {rz: 4}}\n"
    (tmp_path / "r.yaml").write_text(text)
    assert load_recipe(tmp_path / "r.yaml").train.axis_weights == (1.0, 1.0, 1.0, 1.0, 1.0, 4.0)
    tr = Trainer(_recipe(axis_weights=(0.0, 1.0, 2.0, 0.0, 0.0, 3.0)), [dataset], tmp_path / "w")
    pred, target = torch.randn(5, 6), torch.randn(5, 6)
    per = torch.nn.functional.smooth_l1_loss(pred, target, reduction="none")
    assert torch.allclose(tr._regression_loss(pred, target), (per * torch.tensor([0, 1, 2, 0, 0, 3.0])).mean())
    # x alone: one step's Delta gradient reaches only the x output of the Delta head
    only_x = Trainer(_recipe(axis_weights=(1.0, 0.0, 0.0, 0.0, 0.0, 0.0)), [dataset], tmp_path / "x")
    only_x.train_step()
    grad = only_x.model.delta_head[-1].weight.grad
    assert grad[0].abs().sum() > 0 and torch.count_nonzero(grad[1:]) == 0
    assert only_x.fingerprint != tr.fingerprint


def test_a_late_contrastive_term_is_off_then_rises_to_its_weight(dataset, tmp_path):
    """train.contrastive_from: no contrastive loss (nor its cost) before that share of the
    steps, then a weight that rises linearly to the full one; at 0 the network and its
    fingerprint are the default's."""
    (tmp_path / "r.yaml").write_text("name: r\ntrain: {contrastive_from: 0.5, loss_weights: {contrastive: 0.2}}\n")
    assert load_recipe(tmp_path / "r.yaml").train.contrastive_from == 0.5
    from insertionctl.learn.recipe import LossWeights

    late = Trainer(_recipe(steps=8, contrastive_from=0.5, loss_weights=LossWeights(contrastive=0.2)), [dataset],
                   tmp_path / "late")
    weights = []
    for _ in range(8):
        weights.append(late.contrastive_weight())
        row = late.train_step()
        assert ("contrastive" in row) == (weights[-1] > 0)
    assert weights == pytest.approx([0, 0, 0, 0, 0.05, 0.1, 0.15, 0.2])
    full = Trainer(_recipe(steps=8, loss_weights=LossWeights(contrastive=0.2)), [dataset], tmp_path / "full")
    assert full.contrastive_weight() == 0.2 and full.fingerprint != late.fingerprint
    at_zero = Trainer(_recipe(steps=8, contrastive_from=0.0, loss_weights=LossWeights(contrastive=0.2)), [dataset],
                      tmp_path / "zero")
    assert at_zero.fingerprint == full.fingerprint


def test_recipe_augment_switches_reach_the_augmentations(dataset, tmp_path):
    off = Trainer(_recipe(augment_contrastive_rotation_deg=0.0), [dataset], tmp_path / "off")
    assert off.reg_aug.erase_prob == off.reg_aug.random_conv_prob == off.con_aug.erase_prob == 0.0
    assert off.con_aug.rotate_deg == off.reg_aug.rotate_deg == 0.0
    on = Trainer(_recipe(augment_erase=0.5, augment_random_conv=0.25, augment_contrastive_rotation_deg=30.0),
                 [dataset], tmp_path / "on")
    assert (on.reg_aug.erase_prob, on.reg_aug.random_conv_prob, on.con_aug.erase_prob) == (0.5, 0.25, 0.5)
    assert on.con_aug.rotate_deg == 30.0 and on.reg_aug.rotate_deg == 0.0
    assert on.fingerprint != off.fingerprint  # a checkpoint made without them does not resume with them


@pytest.mark.parametrize("text, field", [
    ("name: r\ntrain: {stepz: 3}\n", "train.stepz: unknown key"),
    ("name: r\ntrain: {lr: -1}\n", "train.lr"),
    ("name: r\ntrain: {loss_weights: {delta: x}}\n", "train.loss_weights.delta"),
    ("name: r\ntrain: {augment: {erase: 1.5}}\n", "train.augment.erase"),
    ("name: r\ntrain: {axis_weights: {rz: -1}}\n", "train.axis_weights.rz"),
    ("name: r\ntrain: {axis_weights: {x: 0, y: 0, z: 0, rx: 0, ry: 0, rz: 0}}\n", "train.axis_weights: "),
    ("name: r\ncollect: {supersample: 0}\n", "collect.supersample"),
    ("train: {}\n", "name"),
    ('name: r\ntrain: {steps: "600"}\n', ":2: train.steps: must be a whole number"),
    ("name: r\ntrain: {steps: true}\n", ":2: train.steps: must be a whole number"),
    ("name: r\ntrain: {lr: .inf}\n", ":2: train.lr: must be a finite number"),
    ("name: r\ntrain:\n  steps: 3\n  steps: 4\n", ":4: train.steps: duplicate key"),
])
def test_bad_recipe_is_one_line_naming_file_and_field(tmp_path, text, field):
    path = tmp_path / "r.yaml"
    path.write_text(text)
    with pytest.raises(RecipeError) as e:
        load_recipe(path)
    lines = str(e.value).splitlines()
    assert len(lines) == 1 and lines[0].startswith(str(path)) and field in lines[0]


# ------------------------------------------------------------------ pieces of the step
def test_relation_partners_are_same_task_or_that_tasks_goal(dataset, tmp_path):
    tr = Trainer(_recipe(goal_pair_fraction=0.5), [dataset, dataset], tmp_path)
    labeled = np.arange(40)
    tasks = np.array([0] * 20 + [1] * 20)
    partners = tr._relation_partners(labeled, tasks, n_batch=40)
    goal = partners >= 40
    assert 5 < goal.sum() < 35  # about half go to the goal
    assert np.all(partners[goal] - 40 == tasks[goal])
    assert np.all(tasks[partners[~goal]] == tasks[~goal]) and np.all(partners[~goal] != labeled[~goal])


def test_validation_reports_each_task_of_a_multi_task_network(dataset, tmp_path):
    tr = Trainer(_recipe(val_fraction=0.25), [dataset, dataset], tmp_path)
    val = tr.data.val
    # both tasks read one dataset, so give task 1 only three rows: its row must be those alone
    first, second = val[val[:, 0] == 0], val[val[:, 0] == 1][:3]
    v = tr.evaluate(np.concatenate([first, second]))
    per = v["per_task"]
    assert [t["task"] for t in per] == tr.data.tasks and [t["samples"] for t in per] == [len(first), 3]
    for t, rows in zip(per, (first, second)):
        assert t["delta"] == pytest.approx(tr.evaluate(rows)["delta"], rel=1e-4)
    table = validation_table({**v, "step": 0})
    assert "Delta per task" in table and table.count("| square_peg (") == 2
    assert "per_task" not in Trainer(_recipe(val_fraction=0.25), [dataset], tmp_path / "one").evaluate()


def test_validation_split_is_by_iteration(dataset, tmp_path):
    tr = Trainer(_recipe(val_fraction=0.25), [dataset], tmp_path)
    it = tr.data.iteration[0]
    train_iters, val_iters = set(it[tr.data.train[:, 1]]), set(it[tr.data.val[:, 1]])
    assert val_iters and not train_iters & val_iters
    assert len(val_iters) == 12  # a quarter of 48
    # normalisation is the training labels' statistics
    lab = np.stack([tr.data.labels[0][r] for r in tr.data.train[:, 1]])
    assert np.allclose(tr.data.norm.mean, lab.mean(axis=0))


def test_device_auto_follows_cuda():
    assert pick_device("auto").type == ("cuda" if torch.cuda.is_available() else "cpu")


def test_training_twice_gives_the_same_weights(dataset, tmp_path):
    """Same recipe, data and thread count on CPU: bit-identical weights and losses. (Another
    thread count sums in another order, so its weights differ in the last bits and then drift.)"""
    runs = []
    for name in ("a", "b"):
        tr = Trainer(_recipe(steps=3, eval_every=3, threads=1), [dataset], tmp_path / name)
        tr.fit()
        runs.append((tr.model.state_dict(), [r["total"] for r in tr.history]))
    (wa, la), (wb, lb) = runs
    assert la == lb
    assert [k for k in wa if not torch.equal(wa[k], wb[k])] == []


# ------------------------------------------------------------------ checkpoints
def test_interrupted_training_resumes_to_the_same_weights(dataset, tmp_path):
    clean = Trainer(_recipe(), [dataset], tmp_path / "clean")
    clean.fit()

    def stop_at_3(row):
        if row["step"] == 3:
            raise KeyboardInterrupt

    first = Trainer(_recipe(), [dataset], tmp_path / "resumed")
    with pytest.raises(KeyboardInterrupt):
        first.fit(stop_at_3)
    second = Trainer(_recipe(), [dataset], tmp_path / "resumed")
    assert second.resume() == 3
    second.fit()
    a, b = clean.model.state_dict(), second.model.state_dict()
    for k in a:
        assert torch.allclose(a[k].float(), b[k].float(), atol=1e-5), k
    ck = load_checkpoint(tmp_path / "resumed")
    assert ck["step"] == 4 and len(ck["normalization"]["std"]) == 6
    assert ck["datasets"][0]["task"] == "square_peg" and len(ck["datasets"][0]["spec_hash"]) == 16
    # a different recipe does not silently continue someone else's checkpoint
    other = Trainer(_recipe(lr=1e-3), [dataset], tmp_path / "resumed")
    with pytest.raises(CheckpointError):
        other.resume()


@pytest.fixture(scope="module")
def ac_2pin_dataset(tmp_path_factory) -> Path:
    """A second task's small collection, the new task fine-tuning adapts to: two blades,
    which the square_peg network reads badly (a round peg it already reads well)."""
    from insertionctl.collect.runner import CollectSettings, collect
    from insertionctl.robot.camera_rig import CameraConfig
    from insertionctl.backend import SimConfig

    out = tmp_path_factory.mktemp("ac_2pin_collect")
    settings = CollectSettings(20, 0, seed=2, workers=2, cell=SimConfig(cameras=CameraConfig(size=IMAGE)))
    return collect(load_task(resolve_task("ac_2pin")), out, settings).path


def _planar_error(v: dict) -> float:
    """x + y (mm) + rz (deg): the errors a localization of +-5 mm and +-5 deg spreads alike."""
    return v["delta"]["x"] + v["delta"]["y"] + v["delta"]["rz"]


def test_fine_tuning_trains_the_pretrained_network_on_the_new_task(trained_square_peg, ac_2pin_dataset, tmp_path):
    base_ck = trained_square_peg.out / "checkpoint.pt"
    base = load_checkpoint(base_ck)
    steps = 80  # enough that the new task's error falls clearly, whatever the details of its geometry
    # the finetune recipe's learning rate and no warm-up
    recipe = _recipe(steps=steps, eval_every=steps, lr=2e-4, warmup_steps=0)
    tuned = Trainer(recipe, [ac_2pin_dataset], tmp_path / "tuned", init=base_ck)
    # it starts from the pretrained weights (both encoders) and keeps their normalisation
    assert all(torch.equal(v, base["model"][k]) for k, v in tuned.model.state_dict().items())
    start = {k: v.detach().clone() for k, v in tuned.model.named_parameters()}
    assert np.allclose(tuned.data.norm.std, base["normalization"]["std"])
    assert np.allclose(tuned.data.norm.mean, base["normalization"]["mean"])
    # with a fresh optimiser and schedule: no moments, step 0, the warm-up's first learning rate
    assert tuned.step == 0 and len(tuned.opt.state) == 0
    assert tuned.fingerprint != Trainer(_recipe(steps=steps), [ac_2pin_dataset], tmp_path / "x").fingerprint
    tuned.recalibrate()
    before = tuned.evaluate()
    result = tuned.fit()
    assert result.steps == steps and tuned.history[0]["step"] == 1
    assert tuned.history[0]["lr"] > 0.99 * 2e-4  # the cosine schedule from its top, not from the base's end
    # the weights (not only BatchNorm's statistics, which recalibration re-estimates) moved
    # from the start, and the error on the new task fell
    moved = [k for k, v in tuned.model.named_parameters() if not torch.allclose(v, start[k])]
    assert len(moved) > 20
    after = result.validation
    print(f"held-out Delta on the new task, before / after: {before['delta']} / {after['delta']}")  # pytest -rP
    assert _planar_error(after) < 0.6 * _planar_error(before), (before["delta"], after["delta"])
    assert after["delta"]["rz"] < before["delta"]["rz"], (before["delta"], after["delta"])
    ck = load_checkpoint(tmp_path / "tuned")
    assert ck["step"] == steps and json.loads(ck["init"])["tasks"] == ["square_peg"]
    assert np.allclose(ck["normalization"]["std"], base["normalization"]["std"])


@pytest.mark.parametrize("given_by", ["option", "recipe"])
def test_train_init_through_the_cli(trained_square_peg, ac_2pin_dataset, tmp_path, given_by):
    """`train --init` and a recipe's `train.init` start from the same network, as `run` does."""
    base_ck = trained_square_peg.out / "checkpoint.pt"
    init_field = f", init: '{base_ck}'" if given_by == "recipe" else ""
    recipe = tmp_path / "r.yaml"
    recipe.write_text(f"name: r\ntrain: {{image_size: {IMAGE}, batch_size: 16, steps: 3, eval_every: 3, threads: 1"
                      f"{init_field}}}\n")
    cmd = CLI + ["train", "--task", "ac_2pin", "--dataset", str(ac_2pin_dataset), "--recipe", str(recipe),
                 "--out", str(tmp_path / "t")] + (["--init", str(base_ck)] if given_by == "option" else [])
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "trained ac_2pin: 3 steps" in r.stdout
    ck = load_checkpoint(tmp_path / "t")
    init = json.loads(ck["init"])
    assert ck["step"] == 3 and init["tasks"] == ["square_peg"] and init["fingerprint"] == load_checkpoint(base_ck)["fingerprint"]
    assert [d["task"] for d in ck["datasets"]] == ["ac_2pin"]


def test_fine_tuning_refuses_a_start_network_of_other_optics(dataset, tmp_path):
    base = Trainer(_recipe(steps=1), [dataset], tmp_path / "base")
    base.save()
    # a network trained at another image size cannot be the start
    with pytest.raises(CheckpointError, match="px"):
        Trainer(_recipe(image_size=48), [dataset], tmp_path / "y", init=tmp_path / "base" / "checkpoint.pt")
    # nor one whose images came from other optics (here: anti-aliased, the dataset's are not)
    ck = load_checkpoint(tmp_path / "base" / "checkpoint.pt")
    ck["camera"] = {**ck["camera"], "supersample": 2}
    save_checkpoint(tmp_path / "antialiased.pt", ck)
    with pytest.raises(CheckpointError, match="another camera"):
        Trainer(_recipe(), [dataset], tmp_path / "z", init=tmp_path / "antialiased.pt")


@pytest.mark.parametrize("make", ["junk", "foreign", "truncated"])
def test_corrupt_or_foreign_checkpoint_one_line(dataset, tmp_path, make):
    path = tmp_path / "run" / "checkpoint.pt"
    path.parent.mkdir()
    if make == "junk":
        path.write_bytes(b"\x00garbage" * 100)
    elif make == "foreign":
        torch.save({"weights": torch.zeros(3)}, path)
    else:
        t = Trainer(_recipe(steps=1), [dataset], tmp_path / "good")
        t.save()
        data = (tmp_path / "good" / "checkpoint.pt").read_bytes()
        path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError):
        load_checkpoint(path)
    before = path.read_bytes()
    r = subprocess.run(CLI + ["train", "--task", "square_peg", "--dataset", str(dataset), "--out", str(path.parent),
                              "--steps", "1"], capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "Traceback" not in r.stderr
    assert path.read_bytes() == before  # nothing overwritten


# ------------------------------------------------------------------ it learns
def test_end_to_end_training_beats_the_mean_baseline(trained_square_peg):
    """A few CPU minutes on a real collection bring held-out Delta error to at most half of
    predicting the mean in x, y and z; yaw, the hardest axis from 32 px images, must at
    least clearly beat the mean."""
    v = trained_square_peg.validation
    for axis, ratio in (("x", 0.5), ("y", 0.5), ("z", 0.5), ("rz", 0.8)):
        assert v["delta"][axis] <= ratio * v["delta_mean_baseline"][axis], (axis, v["delta"], v["delta_mean_baseline"])
    out = trained_square_peg.out
    losses = (out / "losses.csv").read_text().splitlines()
    assert len(losses) == 251
    first, last = [float(x) for x in losses[1].split(",")[2:3]], [float(x) for x in losses[-1].split(",")[2:3]]
    assert last[0] < first[0]
    assert (out / "losses.png").stat().st_size > 1000
    assert "mean baseline" in (out / "validation.md").read_text()


def test_a_training_after_an_evaluation_gets_its_cores_back(dataset, tmp_path, restore_torch_threads, monkeypatch):
    """`run` trains task after task (or seed after seed) in one process, and an evaluation
    between them leaves torch on one thread for batch-1 inference. A training with threads 0
    must get all of torch's start-up threads again, or it runs slower and sums in another order
    than the same training run alone, and its weights differ from that run's."""
    from insertionctl.learn import threads

    # the suite's workers start torch on one thread each; a machine's start-up count is more
    monkeypatch.setattr(threads, "STARTUP_THREADS", 2)
    torch.set_num_threads(1)  # as policy.learned.LearnedModel leaves it
    Trainer(_recipe(threads=0), [dataset], tmp_path / "t")
    assert torch.get_num_threads() == 2
    Trainer(_recipe(threads=1), [dataset], tmp_path / "u")
    assert torch.get_num_threads() == 1


# ------------------------------------------------------------------ zoomed views
def test_a_zoomed_network_learns_and_runs_as_a_policy(dataset, tmp_path):
    """train.zoom 2 at half the camera's resolution: the trunk sees the full view and the
    central half at the camera's own pixels, learns from them, and the deployed policy builds
    the same views from a camera image."""
    from insertionctl.learn.data import TrainingData
    from insertionctl.policy.learned import LearnedModel
    from insertionctl.robot.interface import Observation, Wrench
    from insertionctl.pose import Pose

    half = IMAGE // 2
    tr = Trainer(_recipe(image_size=half, zoom=2.0, steps=120, eval_every=120), [dataset], tmp_path / "z")
    result = tr.fit()
    v = result.validation
    for axis in ("x", "y"):
        assert v["delta"][axis] <= 0.7 * v["delta_mean_baseline"][axis], (axis, v["delta"], v["delta_mean_baseline"])
    model = LearnedModel(tmp_path / "z")
    assert model.cfg.zoom == 2.0 and model.model.backbone.conv1.in_channels == 12
    # the policy's answer is the trainer's for the same stored sample
    data = TrainingData([dataset], 0.1, 0, 0)
    b = data.batch(np.array([[0, 0]]))
    left = (b.images[0, :3].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    right = (b.images[0, 3:].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    obs = Observation(left, right, Wrench(b.wrench[0, :3].numpy(), b.wrench[0, 3:].numpy()), Pose.identity(), 0.0)
    tr.model.eval()
    with torch.no_grad():
        want = tr.model.delta_head(tr.model.features(tr._input(b.images), b.wrench))[0].numpy()
    # (plus the calibration offset, which the default recipe keeps)
    assert np.allclose(model.delta(obs), tr.data.norm.denormalise(want + tr._offset("delta")), atol=1e-5)


def test_zoom_on_images_too_small_for_it_is_one_line(dataset, tmp_path):
    from insertionctl.files import BadInput

    with pytest.raises(BadInput, match=r"too small for train.zoom 4 at 16 px \(need 64 px"):
        Trainer(_recipe(image_size=IMAGE // 2, zoom=4.0), [dataset], tmp_path / "z")


# ------------------------------------------------------------------ output calibration
def test_calibration_keeps_the_weights_and_removes_the_heads_mean_error(dataset, tmp_path):
    """train.calibrate changes nothing that is trained; it keeps what the heads miss on average
    on un-augmented training images, and the deployed policy adds it back."""
    from insertionctl.learn.export import load_policy
    from insertionctl.policy.learned import LearnedModel
    from insertionctl.robot.interface import Observation, Wrench
    from insertionctl.pose import Pose

    plain = Trainer(_recipe(steps=6, eval_every=6, threads=1, calibrate=False), [dataset], tmp_path / "plain")
    plain.fit()
    cal = Trainer(_recipe(steps=6, eval_every=6, threads=1, calibrate=True), [dataset], tmp_path / "cal")
    cal.fit()
    wa, wb = plain.model.state_dict(), cal.model.state_dict()
    assert [k for k in wa if not torch.equal(wa[k], wb[k])] == []
    assert "output_offset" not in load_checkpoint(tmp_path / "plain") and "delta_offset" not in plain.validation
    offset = load_checkpoint(tmp_path / "cal")["output_offset"]
    assert load_policy(tmp_path / "cal")["output_offset"] == offset
    # six steps leave a large mean error, and the offset is exactly it, on the rows it was taken from
    rows = cal.data.train[np.sort(np.random.default_rng(cal.t.seed + 2).choice(len(cal.data.train),
                                                                             size=min(1024, len(cal.data.train)),
                                                                             replace=False))]
    cal.model.eval()
    with torch.no_grad():
        b = cal.data.batch(rows)
        miss = (b.label - cal.model.delta_head(cal.model.features(cal._input(b.images), b.wrench))).mean(0).numpy()
    assert np.abs(miss).max() > 0.05
    assert np.allclose(offset["delta"], miss, atol=1e-5)
    assert set(cal.validation["delta_offset"]) == {"x", "y", "z", "rx", "ry", "rz"}
    # the policy of the calibrated network answers the plain one's plus the offset, in metres and radians
    b = cal.data.batch(np.array([[0, 1]]))
    img = (b.images[0].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    obs = Observation(img[..., :3].copy(), img[..., 3:].copy(), Wrench(b.wrench[0, :3].numpy(), b.wrench[0, 3:].numpy()),
                      Pose.identity(), 0.0)
    shift = LearnedModel(tmp_path / "cal").delta(obs) - LearnedModel(tmp_path / "plain").delta(obs)
    assert np.allclose(shift, np.asarray(offset["delta"]) * cal.data.norm.std, atol=1e-6)


def test_a_finished_network_resumed_with_calibrate_flipped_is_its_other_self(dataset, tmp_path):
    """Turning train.calibrate on (or off) over a finished training redoes only the offsets:
    no step is trained, and the result is the file training with the option from the start makes."""
    from insertionctl.learn.trainer import TrainConfig, prepare_training

    Trainer(_recipe(steps=4, eval_every=4, threads=1, calibrate=True), [dataset], tmp_path / "direct").fit()
    folder = tmp_path / "flipped"
    Trainer(_recipe(steps=4, eval_every=4, threads=1, calibrate=False), [dataset], folder).fit()
    plain = load_checkpoint(folder)
    for calibrate in (True, False):
        steps = []
        tr = prepare_training(TrainConfig(_recipe(steps=4, eval_every=4, threads=1, calibrate=calibrate), (dataset,), folder))
        tr.fit(steps.append)
        ck = load_checkpoint(folder)
        assert steps == [] and ck["step"] == 4 and ck["history"] == plain["history"]
        assert [k for k in plain["model"] if not torch.equal(plain["model"][k], ck["model"][k])] == []
        if calibrate:
            assert ck["output_offset"] == load_checkpoint(tmp_path / "direct")["output_offset"]
            assert json.loads(ck["validation"])["delta_offset"] == tr.validation["delta_offset"]
            assert "Calibration offset" in (folder / "validation.md").read_text()
        else:
            assert "output_offset" not in ck and "delta_offset" not in json.loads(ck["validation"])
            assert json.loads(ck["validation"]) == json.loads(plain["validation"])


def test_a_policy_with_a_malformed_offset_is_one_line(dataset, tmp_path):
    from insertionctl.learn.checkpoint import CheckpointError
    from insertionctl.policy.learned import LearnedModel

    Trainer(_recipe(steps=2, eval_every=2, threads=1, calibrate=True), [dataset], tmp_path / "c").fit()
    manifest = tmp_path / "c" / "policy.json"
    doc = json.loads(manifest.read_text())
    doc["output_offset"]["delta"] = [0.0, 1.0]
    manifest.write_text(json.dumps(doc))
    with pytest.raises(CheckpointError, match="output_offset"):
        LearnedModel(manifest)
