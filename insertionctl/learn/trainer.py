"""The training loop: loss = w_c l_contrastive + w_d l_Delta + w_r l_Relation on one shared phi.

Per step, one batch of B rows (labeled and unlabeled) is drawn; one regression augmentation
draw is applied to the whole batch and to the goal observations (so a relation pair is always
augmented alike); Delta and Relation use labeled rows only; two independent contrastive draws
of the same batch (unlabeled rows included) feed InfoNCE; then the key encoder takes its Polyak
step. Labels are normalised per axis by the training set's mean and std, which travel with
the checkpoint.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from insertionctl.files import BadInput, folder_lock
from insertionctl.learn.augment import (AugmentConfig, apply, contrastive_preset, network_input, regression_preset,
                                       sample_params, views)
from insertionctl.learn.checkpoint import CheckpointError, check_weights, load_checkpoint, save_checkpoint
from insertionctl.learn.data import Normalization, TrainingData
from insertionctl.learn.export import export_policy
from insertionctl.layout import CHECKPOINT
from insertionctl.learn.model import InsertionNet, ModelConfig
from insertionctl.learn.recipe import Recipe, drop_options_at_default
from insertionctl.learn.threads import use_threads
from insertionctl.spec.fingerprint import content_hash

SCALE = np.array([1e3, 1e3, 1e3, np.rad2deg(1), np.rad2deg(1), np.rad2deg(1)])  # m, rad -> mm, deg
AXES = ("x", "y", "z", "rx", "ry", "rz")
UNITS = ("mm", "mm", "mm", "deg", "deg", "deg")


def scaled(cfg: AugmentConfig, s: float) -> AugmentConfig:
    """A preset at strength s: 0 = off, 1 = preset, 2 = twice as strong (ranges capped)."""
    if s <= 0:
        return AugmentConfig(size=cfg.size, enabled=False)
    lo, hi = cfg.crop_scale
    clip = lambda v: min(1.0, v)  # noqa: E731
    erase = cfg.erase_max_area * s
    return dataclasses.replace(
        cfg, crop_scale=(max(0.05, 1 - (1 - lo) * s), hi), translate=cfg.translate * s, rotate_deg=cfg.rotate_deg * s,
        brightness=clip(cfg.brightness * s), contrast=clip(cfg.contrast * s), saturation=clip(cfg.saturation * s),
        channel_gain=clip(cfg.channel_gain * s), erase_prob=clip(cfg.erase_prob * s),
        erase_max_area=min(1.0, max(erase, 0.02)) if cfg.erase_prob else 0.0,
        random_conv_prob=clip(cfg.random_conv_prob * s))


def pick_device(name: str) -> torch.device:
    """`auto`, `cpu` or `cuda[:N]`; `files.BadInput` for a name torch does not know or a CUDA
    device it does not see."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(name)
    except RuntimeError:
        raise BadInput(f"device: {name!r} is not a torch device (auto, cpu or cuda)") from None
    if device.type == "cuda" and not torch.cuda.is_available():
        raise BadInput(f"device: {name} requested but torch sees no CUDA device")
    return device


@dataclass
class TrainResult:
    out: Path
    steps: int
    seconds: float
    resumed_from: int
    validation: dict


@dataclass(frozen=True)
class TrainConfig:
    """Everything one training is given: what `train` and `run`'s train stage both build."""

    recipe: Recipe
    datasets: tuple[Path, ...]  # one dataset.h5 (or its folder) per task
    out: Path
    device: str | None = None  # None: the recipe's
    init: Path | None = None  # fine-tune from this trained network
    restart: bool = False  # ignore a checkpoint already in `out`
    # where a cluster worker trains on copies: each copy's path -> the path the checkpoint records
    aliases: tuple[tuple[str, str], ...] = ()


def prepare_training(config: TrainConfig) -> Trainer:
    """The trainer, resumed from `out`'s checkpoint unless `restart` (it then replaces that
    checkpoint at its first save, under the folder's lock, so a refused second process destroys
    nothing). CheckpointError, DatasetError or BadInput, one line, for what it cannot use."""
    trainer = Trainer(config.recipe, list(config.datasets), config.out, config.device, config.init, dict(config.aliases))
    if not config.restart:
        trainer.resume()
    return trainer


def _fingerprint(recipe: Recipe, data: TrainingData) -> str:
    train = dataclasses.asdict(recipe.train)
    # how, not what, is trained; and calibrate, which reads the weights but never changes them,
    # so that a finished network resumes into its calibrated (or uncalibrated) self
    for key in ("device", "threads", "cache_mb", "eval_every", "calibrate"):
        train.pop(key)
    drop_options_at_default(train)
    return content_hash({"train": train, "datasets": data.fingerprints})


class Trainer:
    def __init__(self, recipe: Recipe, dataset_paths: list[Path], out: Path, device: str | None = None,
                 init: Path | None = None, aliases: dict[str, str] | None = None):
        self.recipe = recipe
        self.aliases = aliases or {}
        self.t = t = recipe.train
        self.out = Path(out)
        self.device = pick_device(device or t.device)
        use_threads(t.threads)
        self.data = TrainingData(dataset_paths, t.val_fraction, t.seed, t.cache_mb)
        if t.zoom > 1 and self.data.image_size < t.zoom * t.image_size:
            raise BadInput(f"{dataset_paths[0]}: {self.data.image_size} px images are too small for train.zoom "
                           f"{t.zoom:g} at {t.image_size} px (need {t.zoom * t.image_size:g} px; collect.image_size)")
        torch.manual_seed(t.seed)
        self.model_cfg = ModelConfig(image_size=t.image_size, momentum=t.momentum, zoom=t.zoom)
        self.model = InsertionNet(self.model_cfg).to(self.device)
        self.init = None
        if init is not None:
            self._load_init(Path(init))
        self.opt = torch.optim.AdamW(self.model.trainable_parameters(), lr=t.lr, weight_decay=t.weight_decay)
        self.reg_aug = scaled(regression_preset(t.image_size, t.augment_erase, t.augment_random_conv), t.augment_regression)
        self.con_aug = scaled(contrastive_preset(t.image_size, t.augment_erase, t.augment_contrastive_rotation_deg),
                              t.augment_contrastive)
        self.axis_w = torch.tensor(t.axis_weights, dtype=torch.float32, device=self.device)
        self.gen = torch.Generator().manual_seed(t.seed)
        self.rng = np.random.default_rng(t.seed)
        self.step = 0
        self.history: list[dict] = []
        self.fingerprint = _fingerprint(recipe, self.data) if self.init is None else \
            content_hash({"base": _fingerprint(recipe, self.data), "init": self.init})
        self.goal = self.data.goal_batch()
        self.pool = np.concatenate([self.data.train, self.data.unlabeled])
        self.validation: dict = {}
        self.offsets: dict | None = None  # train.calibrate: what the heads miss on average (normalised units)

    # ------------------------------------------------------------------ state
    def _payload(self) -> dict:
        return {
            "model": self.model.state_dict(),
            "optimizer": self.opt.state_dict(),
            "step": self.step,
            "model_config": dataclasses.asdict(self.model_cfg),
            "camera": json.loads(self.data.datasets[0].attrs["cameras_json"])["config"],
            "normalization": self.data.norm.to_dict(),
            **({"output_offset": self.offsets} if self.offsets is not None else {}),
            "recipe": self.recipe.as_dict(),
            "fingerprint": self.fingerprint,
            "datasets": [{"path": self._recorded(ds.path), "task": task, "spec_hash": ds.attrs.get("spec_hash"), "fingerprint": fp}
                         for ds, task, fp in zip(self.data.datasets, self.data.tasks, self.data.fingerprints)],
            "goals": {task: {"images": img, "wrench": w} for task, img, w in zip(self.data.tasks, self.goal[0], self.goal[1])},
            "rng": json.dumps(self.rng.bit_generator.state),
            "generator": self.gen.get_state(),
            "history": json.dumps(self.history),
            "validation": json.dumps(self.validation),
            "init": json.dumps(self.init),
        }

    def _recorded(self, path: Path) -> str:
        return self.aliases.get(str(path), str(path))

    def _load_init(self, path: Path) -> None:
        """Fine-tuning: start from a pretrained network's weights (both encoders) and keep its
        label normalisation, so its heads' outputs mean what they meant; the optimiser and the
        schedule start afresh."""
        ck = load_checkpoint(path, map_location=self.device)
        cfg = ck.get("model_config", {})
        if cfg.get("image_size") != self.t.image_size:
            raise CheckpointError(f"{path}: trained at {cfg.get('image_size')} px, the recipe trains at {self.t.image_size} px")
        if cfg.get("zoom", 1.0) != self.t.zoom:
            raise CheckpointError(f"{path}: trained with train.zoom {cfg.get('zoom', 1.0):g}, the recipe's is {self.t.zoom:g}")
        from insertionctl.robot.camera_rig import camera_from_dict

        # the raw resolution may differ (both are resized to image_size); the optics may not
        mine = json.loads(self.data.datasets[0].attrs["cameras_json"])["config"]
        if dataclasses.replace(camera_from_dict(ck.get("camera", {})), size=1) != \
                dataclasses.replace(camera_from_dict(mine), size=1):
            raise CheckpointError(f"{path}: trained on images from another camera ({ck.get('camera')}); "
                                  f"the dataset's is {mine}")
        check_weights(path, self.model.state_dict(), ck["model"])
        self.model.load_state_dict(ck["model"])
        self.data.norm = Normalization.from_dict(ck["normalization"])
        self.init = {"path": self._recorded(path), "fingerprint": ck.get("fingerprint"), "tasks": [d["task"] for d in ck["datasets"]]}

    def resume(self) -> int:
        """Continue from `out/checkpoint.pt` when it was made by this recipe on these data."""
        path = self.out / CHECKPOINT
        if not path.exists():
            return 0
        ck = load_checkpoint(path, map_location=self.device)
        if ck.get("fingerprint") != self.fingerprint:
            raise CheckpointError(f"{path}: made with another recipe or dataset; use another --out or --restart")
        check_weights(path, self.model.state_dict(), ck["model"])
        self.model.load_state_dict(ck["model"])
        self.opt.load_state_dict(ck["optimizer"])
        self.step = int(ck["step"])
        self.rng.bit_generator.state = json.loads(ck["rng"])
        self.gen.set_state(ck["generator"])
        self.history = json.loads(ck["history"])
        self.validation = json.loads(ck["validation"])
        self.offsets = ck.get("output_offset")
        return self.step

    def save(self) -> None:
        payload = self._payload()
        # the policy first: a kill between the two leaves it newer than the checkpoint, never older
        export_policy(payload, self.out)
        save_checkpoint(self.out / CHECKPOINT, payload)

    # ------------------------------------------------------------------ one step
    def _lr(self) -> float:
        t = self.t
        if self.step < t.warmup_steps:
            return t.lr * (self.step + 1) / t.warmup_steps
        progress = (self.step - t.warmup_steps) / max(1, t.steps - t.warmup_steps)
        return t.lr * (0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * min(1.0, progress))))

    def _relation_partners(self, labeled_rows: np.ndarray, tasks: np.ndarray, n_batch: int) -> np.ndarray:
        """Index of each labeled row's partner in [batch rows..., goal rows...]."""
        partners = np.empty(len(labeled_rows), dtype=np.int64)
        for j, (i, task) in enumerate(zip(labeled_rows, tasks[labeled_rows])):
            same = labeled_rows[(tasks[labeled_rows] == task) & (labeled_rows != i)]
            if len(same) == 0 or self.rng.random() < self.t.goal_pair_fraction:
                partners[j] = n_batch + task
            else:
                partners[j] = self.rng.choice(same)
        return partners

    def _regression_loss(self, pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """Smooth L1 on normalised labels, each axis weighted (recipe `axis_weights`)."""
        return (F.smooth_l1_loss(pred, target, reduction="none") * self.axis_w).mean()

    def _views(self, images: torch.Tensor) -> torch.Tensor:
        return views(images, self.t.image_size, self.t.zoom)

    def _input(self, images: torch.Tensor) -> torch.Tensor:
        return network_input(images, self.t.image_size, self.t.zoom)

    def contrastive_weight(self) -> float:
        """The contrastive term's weight at this step: off for the first `contrastive_from` of
        the steps, then rising linearly to its full weight at the last step."""
        t = self.t
        start = t.contrastive_from * t.steps
        if not t.loss_weights.contrastive or self.step < start:
            return 0.0
        if not t.contrastive_from:
            return t.loss_weights.contrastive
        return t.loss_weights.contrastive * min(1.0, (self.step + 1 - start) / max(1.0, t.steps - start))

    def train_step(self) -> dict:
        t, w = self.t, self.t.loss_weights
        dev = self.device
        rows = self.pool[self.rng.choice(len(self.pool), size=min(t.batch_size, len(self.pool)), replace=False)]
        b = self.data.batch(rows)
        images, wrench = b.images.to(dev), b.wrench.to(dev)
        labeled = b.labeled.numpy()
        for group in self.opt.param_groups:
            group["lr"] = self._lr()
        self.model.train()
        losses = {}
        total = torch.zeros((), device=dev)
        lab_rows = np.nonzero(labeled)[0]
        if (w.delta or w.relation) and len(lab_rows):
            params = sample_params(self.reg_aug, self.gen)
            g_img, g_ft, g_lab = (x.to(dev) for x in self.goal)
            x = apply(params, self._views(torch.cat([images, g_img])))
            f = self.model.features(x, torch.cat([wrench, g_ft]))
            y_all = torch.cat([b.label.to(dev), g_lab])
            li = torch.from_numpy(lab_rows).to(dev)
            if w.delta:
                losses["delta"] = self._regression_loss(self.model.delta_head(f[li]), y_all[li])
                total = total + w.delta * losses["delta"]
            if w.relation:
                k = torch.from_numpy(self._relation_partners(lab_rows, b.task.numpy(), len(rows))).to(dev)
                pred = self.model.relation_from_features(f[li], f[k])
                losses["relation"] = self._regression_loss(pred, y_all[li] - y_all[k])
                total = total + w.relation * losses["relation"]
        wc = self.contrastive_weight()
        if wc:
            va = apply(sample_params(self.con_aug, self.gen), self._views(images))
            vb = apply(sample_params(self.con_aug, self.gen), self._views(images))
            losses["contrastive"] = self.model.contrastive_loss(va, vb)
            total = total + wc * losses["contrastive"]
        self.opt.zero_grad(set_to_none=True)
        total.backward()
        self.opt.step()
        if w.contrastive:
            self.model.momentum_update()
        self.step += 1
        row = {"step": self.step, "lr": self._lr(), "total": float(total.detach())}
        row.update({k: float(v.detach()) for k, v in losses.items()})
        self.history.append(row)
        return row

    # ------------------------------------------------------------------ validation
    @torch.no_grad()
    def recalibrate(self, batches: int = 8) -> None:
        """Re-estimate BatchNorm statistics on un-augmented training images.

        Every batch shares one augmentation draw, so each batch's statistics are those of one
        colour jitter or one random convolution, and the running averages they leave are not
        those of real images, which spoils validation and the deployed policy alike
        (docs/decisions/0011-batchnorm-re-estimation.md). Only the running statistics change,
        not the weights.
        """
        bns = [m for m in self.model.backbone.modules() if isinstance(m, torch.nn.BatchNorm2d)]
        saved = [m.momentum for m in bns]
        for m in bns:
            m.reset_running_stats()
            m.momentum = None  # cumulative average over the calibration batches
        self.model.train()
        rng = np.random.default_rng(self.t.seed + 1)
        for _ in range(batches):
            rows = self.pool[rng.choice(len(self.pool), size=min(self.t.batch_size, len(self.pool)), replace=False)]
            b = self.data.batch(rows)
            self.model.features(self._input(b.images.to(self.device)), b.wrench.to(self.device))
        for m, mom in zip(bns, saved):
            m.momentum = mom
        # the key encoder carries copies of these buffers (momentum_update); keep it so, or
        # it would depend on when a calibration happened (e.g. at a Ctrl-C)
        for q, k in zip(self.model.backbone.buffers(), self.model.key_backbone.buffers(), strict=True):
            k.copy_(q)
        self.model.eval()

    @torch.no_grad()
    def calibrate_outputs(self, rows: int = 1024) -> None:
        """train.calibrate: the mean error of the Delta head, and of the Relation head towards
        the goal, on un-augmented training images, kept as offsets the policy adds.

        Trained on augmented images, the heads are off by a steady amount on the plain images
        the policy sees, and in closed loop the plug settles that far from the hole, however
        small the error's spread (docs/decisions/0023-output-calibration.md). The weights do
        not change, so training and its resume do not either."""
        if not self.t.calibrate:
            self.offsets = None
            return
        self.model.eval()
        rng = np.random.default_rng(self.t.seed + 2)
        pick = self.data.train[np.sort(rng.choice(len(self.data.train), size=min(rows, len(self.data.train)),
                                                  replace=False))]
        g_img, g_ft, g_lab = (x.to(self.device) for x in self.goal)
        fg = self.model.features(self._input(g_img), g_ft)
        miss_delta, miss_rel = [], []
        for start in range(0, len(pick), 128):
            part = pick[start:start + 128]
            b = self.data.batch(part)
            f = self.model.features(self._input(b.images.to(self.device)), b.wrench.to(self.device))
            y = b.label.to(self.device)
            task = torch.from_numpy(part[:, 0]).to(self.device)
            miss_delta.append(y - self.model.delta_head(f))
            miss_rel.append((y - g_lab[task]) - self.model.relation_from_features(f, fg[task]))
        self.offsets = {"delta": torch.cat(miss_delta).mean(0).cpu().tolist(),
                        "relation": torch.cat(miss_rel).mean(0).cpu().tolist()}

    def _offset(self, head: str) -> np.ndarray:
        return np.zeros(6) if self.offsets is None else np.asarray(self.offsets[head], dtype=float)

    @torch.no_grad()
    def evaluate(self, rows: np.ndarray | None = None) -> dict:
        """Median absolute error per axis (mm, deg) on held-out rows, beside predict-the-mean."""
        rows = self.data.val if rows is None else rows
        if len(rows) == 0:
            return {}
        self.model.eval()
        norm = self.data.norm
        preds, truth, feats = [], [], []
        for start in range(0, len(rows), 128):
            b = self.data.batch(rows[start:start + 128])
            x = self._input(b.images.to(self.device))
            f = self.model.features(x, b.wrench.to(self.device))
            feats.append(f)
            preds.append(self.model.delta_head(f).cpu().numpy())
            truth.append(b.label.numpy())
        f = torch.cat(feats)
        pred = norm.denormalise(np.concatenate(preds) + self._offset("delta"))
        true = norm.denormalise(np.concatenate(truth))
        g_img, g_ft, g_lab = (x.to(self.device) for x in self.goal)
        fg = self.model.features(self._input(g_img), g_ft)
        tasks = rows[:, 0]
        goal_true = norm.denormalise(g_lab.cpu().numpy())
        # relation towards the goal: Delta_i - Delta_goal, in label units
        rel_goal = (self.model.relation_from_features(f, fg[torch.from_numpy(tasks).to(self.device)]).cpu().numpy()
                    + self._offset("relation")) * norm.std
        rel_goal_true = true - goal_true[tasks]
        # relation between two held-out samples of the same task
        perm = np.random.default_rng(0).permutation(len(rows))
        rel_pair = self.model.relation_from_features(f, f[torch.from_numpy(perm).to(self.device)]).cpu().numpy() * norm.std
        rel_pair_true = true - true[perm]
        mean = norm.mean

        def med(err):
            return {a: float(np.median(np.abs(err[:, i])) * SCALE[i]) for i, a in enumerate(AXES)}

        report = {
            "samples": int(len(rows)),
            "delta": med(pred - true),
            "delta_mean_baseline": med(mean - true),
            "relation_to_goal": med(rel_goal - rel_goal_true),
            "relation_to_goal_baseline": med((mean - goal_true[tasks]) - rel_goal_true),
            "relation_pairs": med(rel_pair - rel_pair_true),
            "relation_pairs_baseline": med(-rel_pair_true),
            "units": dict(zip(AXES, UNITS)),
        }
        if self.offsets is not None:  # what calibration adds to Delta, mm and deg as the errors
            report["delta_offset"] = {a: float(self._offset("delta")[i] * norm.std[i] * SCALE[i]) for i, a in enumerate(AXES)}
        report["delta_ratio_to_baseline"] = {a: report["delta"][a] / max(report["delta_mean_baseline"][a], 1e-12) for a in AXES}
        if len(self.data.tasks) > 1:
            # pooled medians hide a task the network has not learned (say, one whose yaw is
            # invisible beside four whose yaw is learned); the per-task rows show it
            report["per_task"] = [
                {"task": name, "samples": int(m.sum()), "delta": med(pred[m] - true[m]),
                 "delta_mean_baseline": med(mean - true[m])}
                for i, name in enumerate(self.data.tasks) if (m := tasks == i).any()]
        return report

    # ------------------------------------------------------------------ the loop
    def fit(self, on_step=None) -> TrainResult:
        """Train to `steps`, checkpointing every `eval_every`; `files.FolderBusy` while
        another process trains into the same folder."""
        with folder_lock(self.out):
            return self._fit(on_step)

    def _fit(self, on_step) -> TrainResult:
        started = time.time()
        resumed = self.step
        try:
            while self.step < self.t.steps:
                row = self.train_step()
                if on_step is not None:
                    on_step(row)
                if self.step % self.t.eval_every == 0 or self.step == self.t.steps:
                    self.recalibrate()
                    self.calibrate_outputs()
                    self.validation = self.evaluate()
                    self.validation["step"] = self.step
                    self.save()
                    write_reports(self.out, self.history, self.validation)
        except KeyboardInterrupt:
            self.recalibrate()
            self.calibrate_outputs()
            self.save()
            write_reports(self.out, self.history, self.validation)
            raise
        if (self.offsets is not None) != self.t.calibrate:  # a finished network, resumed with calibrate flipped
            self.calibrate_outputs()
            self.validation = {**self.evaluate(), "step": self.step}
            self.save()
            write_reports(self.out, self.history, self.validation)
        return TrainResult(self.out, self.step, time.time() - started, resumed, self.validation)


def write_reports(out: Path, history: list[dict], validation: dict) -> None:
    """losses.csv, losses.png, validation.json, validation.md (atomic writes)."""

    from insertionctl.files import write_atomic, write_figure, write_json

    keys = ["step", "lr", "total", "delta", "relation", "contrastive"]
    lines = [",".join(keys)] + [",".join("" if r.get(k) is None else f"{r[k]:.6g}" for k in keys) for r in history]
    write_atomic(out / "losses.csv", ("\n".join(lines) + "\n").encode())
    if history:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4))
        steps = [r["step"] for r in history]
        for k in ("total", "delta", "relation", "contrastive"):
            vals = [r.get(k) for r in history]
            if any(v is not None for v in vals):
                ax.plot(steps, [np.nan if v is None else v for v in vals], label=k, lw=1)
        ax.set_yscale("log")
        ax.set_xlabel("step")
        ax.set_ylabel("loss")
        ax.legend()
        ax.grid(alpha=0.3)
        fig.tight_layout()
        write_figure(out / "losses.png", fig)
    if validation:
        write_json(out / "validation.json", validation)
        write_atomic(out / "validation.md", validation_table(validation).encode())


def validation_table(v: dict) -> str:
    rows = [("Delta", "delta"), ("mean baseline", "delta_mean_baseline"), ("Relation to goal", "relation_to_goal"),
            ("  its baseline", "relation_to_goal_baseline"), ("Relation pairs", "relation_pairs"),
            ("  its baseline", "relation_pairs_baseline")]

    def line(label: str, cells) -> str:
        return f"| {label} | " + " | ".join(cells) + " |\n"

    def head(label: str) -> str:
        return line(label, (f"{a} ({u})" for a, u in zip(AXES, UNITS))) + "|---" * (len(AXES) + 1) + "|\n"

    text = f"Held-out samples: {v.get('samples')} (step {v.get('step')})\n\n" + head("median abs error")
    text += "".join(line(name, (f"{v[key][a]:.2f}" for a in AXES)) for name, key in rows if key in v)
    if "delta_offset" in v:  # train.calibrate: already inside the rows above
        text += "\nCalibration offset added to Delta\n\n" + head("offset") + line("Delta", (f"{v['delta_offset'][a]:+.2f}" for a in AXES))
    if v.get("per_task"):
        text += "\nDelta per task (mean baseline in brackets)\n\n" + head("task (samples)")
        text += "".join(line(f"{t['task']} ({t['samples']})",
                             (f"{t['delta'][a]:.2f} ({t['delta_mean_baseline'][a]:.2f})" for a in AXES))
                        for t in v["per_task"])
    return text
