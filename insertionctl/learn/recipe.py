"""Recipes: training and experiment settings in YAML (`recipes/*.yaml`), validated like task files.

A recipe is independent of the task: the same `default.yaml` trains any connector. Units at
the YAML boundary follow the task files (`_mm`, `_deg`, `_s`); these settings are mostly
unitless (steps, rates, weights).

Recipes are read by the task files' machinery (`insertionctl.spec.document`): the same size,
nesting and alias limits, duplicate keys refused, strict types (no "600" or true for a number),
finite numbers only, and one `file:line: field.path: reason` line per problem.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from insertionctl.errors import ProblemsError
from insertionctl.spec import document

RECIPES_DIR = Path(__file__).resolve().parents[1] / "shipped" / "recipes"  # package data; `recipes/` links here


MAX_SEED = 2**32 - 1  # numpy and torch both take 0 .. 2**32 - 1


class RecipeError(ProblemsError):
    """A recipe file's problems, or a recipe name that resolves to nothing."""


class _Doc(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


class LossWeightsDoc(_Doc):
    contrastive: float = Field(1.0, ge=0, description="Weight of the InfoNCE term (0 switches it off).")
    delta: float = Field(1.0, ge=0, description="Weight of the Delta regression term.")
    relation: float = Field(1.0, ge=0, description="Weight of the Relation regression term.")


class AxisWeightsDoc(_Doc):
    """Labels are normalised per axis (by the training set's std), so 1 everywhere weighs each
    axis's error in its own spread; a larger weight buys precision on that axis."""
    x: float = Field(1.0, ge=0)
    y: float = Field(1.0, ge=0)
    z: float = Field(1.0, ge=0)
    rx: float = Field(1.0, ge=0)
    ry: float = Field(1.0, ge=0)
    rz: float = Field(1.0, ge=0)

    @model_validator(mode="after")
    def _not_all_zero(self) -> "AxisWeightsDoc":
        if not any(self.model_dump().values()):
            raise ValueError("at least one axis weight must be positive")
        return self


class AugmentDoc(_Doc):
    regression: float = Field(1.0, ge=0, le=2, description="Strength of the Delta/Relation augmentations (0 = off, 1 = preset).")
    contrastive: float = Field(1.0, ge=0, le=2, description="Strength of the contrastive augmentations (0 = off, 1 = preset).")
    erase: float = Field(0.5, ge=0, le=1, description="Chance per batch that one box of every image is erased, in the "
                                                      "regression and contrastive views (the paper's augmentation).")
    contrastive_rotation_deg: float = Field(30.0, ge=0, le=180, description="Largest rotation of the contrastive views "
                                                                            "either way (deg; the paper's strong rotation).")
    random_conv: float = Field(0.25, ge=0, le=1, description="Chance per batch of a random 3x3 colour convolution in the "
                                                             "regression views (the paper's augmentation).")


class TrainDoc(_Doc):
    image_size: int = Field(64, ge=16, le=512, description="Network input size (px).")
    batch_size: int = Field(64, ge=2, le=4096, description="Samples per step; every sample of a batch shares one augmentation.")
    steps: int = Field(600, ge=1, description="Optimiser steps.")
    lr: float = Field(5e-4, gt=0, le=1, description="AdamW learning rate (cosine decay to 5% over the steps).")
    weight_decay: float = Field(1e-4, ge=0, le=1, description="AdamW weight decay.")
    warmup_steps: int = Field(20, ge=0, description="Linear learning-rate warm-up.")
    seed: int = Field(0, ge=0, le=MAX_SEED, description="Seed of batches, augmentations and initialisation.")
    val_fraction: float = Field(0.1, ge=0, lt=1, description="Share of labeled iterations held out for validation.")
    eval_every: int = Field(100, ge=1, description="Validate and checkpoint every this many steps.")
    goal_pair_fraction: float = Field(0.3, ge=0, le=1, description="Share of relation pairs whose second member is the goal (final-state) observation.")
    momentum: float = Field(0.999, ge=0, le=1, description="Polyak momentum m of the contrastive key encoder.")
    contrastive_from: float = Field(0.0, ge=0, lt=1, description="Share of the steps trained without the contrastive "
                                    "term; from there its weight rises linearly to loss_weights.contrastive at "
                                    "the last step (0: the full weight throughout).")
    loss_weights: LossWeightsDoc = Field(default_factory=LossWeightsDoc)
    axis_weights: AxisWeightsDoc = Field(default_factory=AxisWeightsDoc,
                                         description="Weight of each label axis in the Delta and Relation losses.")
    augment: AugmentDoc = Field(default_factory=AugmentDoc)
    cache_mb: int = Field(2048, ge=0, description="Images up to this size are held in memory; beyond, batches are read from disk.")
    device: Literal["auto", "cpu", "cuda"] = Field("auto", description="auto: CUDA when present.")
    threads: int = Field(0, ge=0, description="CPU threads for torch (0: all cores).")
    zoom: float = Field(1.0, ge=1, le=8, description="Above 1: the network also sees the central 1/zoom of each camera "
                                                     "image at image_size px (collect.image_size must be at least "
                                                     "zoom x image_size).")
    calibrate: bool = Field(False, description="Keep the heads' mean error on un-augmented training images as an "
                                               "offset the policy adds.")
    init: str | None = Field(None, min_length=1, description="Fine-tune: start from this trained network (a checkpoint.pt "
                                                             "or its train folder, relative to the working directory), "
                                                             "as train --init.")


class CollectDoc(_Doc):
    iterations: int | None = Field(None, ge=1, description="Algorithm 1 iterations (default: the task's).")
    unlabeled: int | None = Field(None, ge=0, description="Unlabeled samples (default: the task's).")
    workers: int = Field(2, ge=1, description="Collection worker processes.")
    image_size: int = Field(64, ge=16, le=512, description="Wrist camera resolution (px).")
    supersample: int = Field(1, ge=1, le=4, description="Anti-aliasing: render k x k points per pixel and average them (1: off).")
    regrasp: bool | None = Field(None, description="A grasp per labeled iteration (the task's collection.regrasp, for "
                                                   "every task the recipe runs); null: each task's own.")


class EvalDoc(_Doc):
    policies: list[Literal["default", "oracle", "straight", "spiral", "delta", "relation"]] = Field(
        default_factory=lambda: ["default"], description="Policies `run` evaluates; default = the task's execution.policy.")
    trials: int = Field(50, ge=1, description="Trials per policy in `run`.")
    seed: int = Field(0, ge=0, le=MAX_SEED, description="Seed of the trial targets.")
    record: int = Field(2, ge=0, description="GIFs of the first K trials.")
    bounded: bool = Field(False, description="Learned policies keep to the region the task's localization error allows "
                                             "(eval --bounded).")
    grasp: Literal["fresh", "carry"] | None = Field(None, description="fresh: a new grasp draw per trial; carry: the "
                                                                       "previous trial's (eval --grasp; default: the task's).")
    regrasp: bool = Field(False, description="With grasp carry: re-grasp after a failed trial (eval --regrasp).")
    insert_only: bool = Field(False, description="A multi-step task runs its insert step only (eval --insert-only).")
    workers: int = Field(1, ge=1, description="Worker processes for fresh-grasp trials (eval --workers); carry's run "
                                              "one after another.")

    @model_validator(mode="after")
    def _regrasp_needs_carry(self) -> "EvalDoc":
        if self.regrasp and self.grasp != "carry":
            raise ValueError("regrasp needs grasp: carry (fresh draws a grasp every trial)")
        return self


class RecipeDoc(_Doc):
    name: str = Field(description="Recipe name, as `--recipe` takes it.")
    description: str = Field("", description="What the recipe is for, for people.")
    tasks: list[str] = Field(default_factory=list, description="Train one network on these tasks (default: the task given).")
    hold_out: bool = Field(False, description="Transfer: train on `tasks` (default: every shipped task) except the task being run, "
                                              "which contributes no data; it is only evaluated.")
    train: TrainDoc = Field(default_factory=TrainDoc, description="The network and its training schedule (train stage).")
    collect: CollectDoc = Field(default_factory=CollectDoc, description="The collection's size, camera and workers (collect stage).")
    eval: EvalDoc = Field(default_factory=EvalDoc, description="What `run` evaluates, and how (one eval stage per policy).")

    @model_validator(mode="after")
    def _zoom_has_pixels(self) -> "RecipeDoc":
        need = self.train.zoom * self.train.image_size
        if self.train.zoom > 1 and self.collect.image_size < need:
            raise ValueError(f"train.zoom {self.train.zoom:g} needs collect.image_size at least {need:g} px "
                             f"(got {self.collect.image_size}): the central part would be upsampled, not seen closer")
        return self


@dataclass(frozen=True)
class EvalPlan:
    policies: tuple[str, ...] = ("default",)
    trials: int = 50
    seed: int = 0
    record: int = 2
    bounded: bool = False
    grasp: str | None = None  # None: the task's evaluation.grasp
    regrasp: bool = False
    insert_only: bool = False
    workers: int = 1


@dataclass(frozen=True)
class LossWeights:
    contrastive: float = 1.0
    delta: float = 1.0
    relation: float = 1.0


@dataclass(frozen=True)
class TrainSettings:
    image_size: int = 64
    batch_size: int = 64
    steps: int = 600
    lr: float = 5e-4
    weight_decay: float = 1e-4
    warmup_steps: int = 20
    seed: int = 0
    val_fraction: float = 0.1
    eval_every: int = 100
    goal_pair_fraction: float = 0.3
    momentum: float = 0.999
    loss_weights: LossWeights = field(default_factory=LossWeights)
    axis_weights: tuple[float, ...] = (1.0,) * 6  # x, y, z, rx, ry, rz
    augment_regression: float = 1.0
    augment_contrastive: float = 1.0
    augment_erase: float = 0.5
    augment_random_conv: float = 0.25
    augment_contrastive_rotation_deg: float = 30.0
    cache_mb: int = 2048
    device: str = "auto"
    threads: int = 0
    zoom: float = 1.0
    calibrate: bool = False
    contrastive_from: float = 0.0


@dataclass(frozen=True)
class CollectPlan:
    iterations: int | None = None
    unlabeled: int | None = None
    workers: int = 2
    image_size: int = 64
    supersample: int = 1
    regrasp: bool | None = None  # None: the task's collection.regrasp


@dataclass(frozen=True)
class Recipe:
    name: str
    description: str = ""
    tasks: tuple[str, ...] = ()
    hold_out: bool = False
    train: TrainSettings = field(default_factory=TrainSettings)
    collect: CollectPlan = field(default_factory=CollectPlan)
    eval: EvalPlan = field(default_factory=EvalPlan)
    source: str = ""
    init: str | None = None  # train.init: a pretrained network to fine-tune from

    def as_dict(self) -> dict:
        d = asdict(self)
        d.pop("source")
        return d


def drop_options_at_default(train: dict) -> dict:
    """A train settings dict as keys and fingerprints hash it: zoom, calibrate and
    contrastive_from only where they are on, so that those made before the options stay valid."""
    if train.get("zoom", 1.0) == 1.0:
        train.pop("zoom", None)
    if not train.get("calibrate", False):
        train.pop("calibrate", None)
    if train.get("contrastive_from", 0.0) == 0.0:
        train.pop("contrastive_from", None)
    return train


def resolve_recipe(name_or_path: str | Path | None) -> Path:
    return document.resolve_file("default" if name_or_path is None else name_or_path, "recipe", "recipes", RECIPES_DIR,
                                 RecipeError)


def load_recipe(path: str | Path) -> Recipe:
    """Read and validate a recipe file. Raises `RecipeError`, one line per problem."""
    path = Path(path)
    doc, problems, _, _ = document.read_document(path, RecipeDoc, "recipe", RecipeError)
    problems = sorted(problems, key=lambda p: p.line or 0)
    if problems:
        raise RecipeError("\n".join(str(p) for p in problems), problems)
    assert doc is not None
    return recipe_from_doc(doc, str(path))


def recipe_from_doc(doc: RecipeDoc, source: str) -> Recipe:
    """The recipe a validated document describes (`source`: where it was read, for messages)."""
    t = doc.train
    train = TrainSettings(
        t.image_size, t.batch_size, t.steps, t.lr, t.weight_decay, t.warmup_steps, t.seed, t.val_fraction,
        t.eval_every, t.goal_pair_fraction, t.momentum,
        LossWeights(t.loss_weights.contrastive, t.loss_weights.delta, t.loss_weights.relation),
        tuple(t.axis_weights.model_dump().values()),
        t.augment.regression, t.augment.contrastive, t.augment.erase, t.augment.random_conv,
        t.augment.contrastive_rotation_deg, t.cache_mb, t.device, t.threads, zoom=t.zoom, calibrate=t.calibrate,
        contrastive_from=t.contrastive_from)
    c = doc.collect
    v = doc.eval
    return Recipe(doc.name, doc.description, tuple(doc.tasks), doc.hold_out, train,
                  CollectPlan(c.iterations, c.unlabeled, c.workers, c.image_size, c.supersample, c.regrasp),
                  EvalPlan(tuple(v.policies), v.trials, v.seed, v.record, v.bounded, v.grasp, v.regrasp, v.insert_only,
                           v.workers),
                  source, t.init)
