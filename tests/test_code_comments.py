"""Comments, docstrings and descriptions say why, briefly; the figures behind a choice (trial
counts, errors before and after, timings) live in docs/decisions/, where they can be dated and
rerun, not beside the code, where they go stale. Specifications and defaults ("clipped at
10 mm", "0.5 mm chamfer") are not results and stay."""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest
import yaml

from insertionctl import cellfile
from insertionctl.learn import recipe
from insertionctl.spec import schema

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "insertionctl" / "shipped"

NUM = r"\d+(?:\.\d+)?"
UNIT = r"(?:mm|deg|degrees|N|ms|s|px|%)(?!\w)"
FRACTION = r"\b\d+/\d+\b"
# each pattern is one way a sentence quotes what a run gave
RESULT = [re.compile(p, re.IGNORECASE) for p in (
    rf"{FRACTION}.{{0,40}}?{FRACTION}",  # "90/100 -> 100/100", "19/50 at one seed and 50/50"
    rf"\b(?:inserted|inserts|gave|gives|went|scored|succeeded|failed)\b\D{{0,20}}{FRACTION}",
    r"\b(?:inserted|gave|scored) (?:only |just |all )?\d",
    rf"{NUM} ?% (?:faster|slower|quicker|better|worse|fewer|more|less|lower|higher)\b",
    rf"\b(?:\d+-fold|twofold|threefold|tenfold)\b|\b{NUM}x (?:faster|slower)\b",
    rf"\b(?:fell|rose|dropped|improved|climbed)\b (?:from |to |by )?(?:about )?{NUM}",
    rf"\b(?:fell|rose|dropped|went|improved|grew|shrank|takes?|took|brings?|brought|cuts?|lowers?)\b"
    rf"[^.;]{{0,60}}?\bfrom {NUM}\D{{0,8}}? to {NUM}",
    rf"{NUM} ?{UNIT}[^.;]{{0,25}}?\b(?:vs\.?|versus|against) {NUM}",  # "6.2 deg vs 1.6 deg"
    r"\(measured\b|\bmeasured[:,]|\bmeasured\b[^.;)]{0,40}?\d",
    rf"\bheld-out\b[^.;]{{0,30}}?{NUM} ?(?:mm|deg)\b",
    rf"\b(?:took|takes|trains in|ran in|runs in|expect) (?:about |roughly |only )?{NUM} ?"
    rf"(?:ms|s|min|minutes|seconds|h|hours)\b|\b(?:about|roughly) {NUM} ?(?:minutes|min|seconds|hours)\b",
    rf"{NUM} ?(?:mm|deg|degrees|N) over \d+ trials\b|\b\d+ (?:rows|trials|samples) for \d+ trials\b",
    rf"\bby (?:about|roughly|nearly|almost) {NUM} ?{UNIT}",
    rf"\b{NUM} ?N (?:spike|peak)\b",
)] + [re.compile(r"\bx\d+\.\d+")]  # "x1.16 slower" (case-sensitive: X0 is a symbol)


def quotes_a_result(text: str) -> str | None:
    """The part of `text` that reads as a measured result, or None."""
    text = " ".join(text.split())
    for pattern in RESULT:
        m = pattern.search(text)
        if m:
            return m.group(0)
    return None


def _python_texts(path: Path):
    """(line, text) of every docstring and comment; consecutive whole-line comments are one text."""
    src = path.read_text(encoding="utf-8")
    lines = src.splitlines()
    block: list[str] = []
    start = last = 0
    for tok in tokenize.generate_tokens(io.StringIO(src).readline):
        if tok.type != tokenize.COMMENT:
            continue
        row = tok.start[0]
        whole_line = not lines[row - 1][:tok.start[1]].strip()
        if block and whole_line and row == last + 1:
            block.append(tok.string.lstrip("#"))
        else:
            if block:
                yield start, " ".join(block)
            block, start = [tok.string.lstrip("#")], row
        last = row if whole_line else -1
    if block:
        yield start, " ".join(block)
    for node in ast.walk(ast.parse(src)):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node, clean=False)
            if doc:
                yield node.body[0].lineno, doc


def _yaml_texts(path: Path):
    """(line, text) of every comment, and the prose fields, of a shipped YAML file."""
    block: list[str] = []
    start = 0
    for row, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        m = re.search(r"(?:^|\s)#(.*)$", line)
        if m and not line[:m.start()].strip() and block:
            block.append(m.group(1))
            continue
        if block:
            yield start, " ".join(block)
            block = []
        if m:
            if line[:m.start()].strip():
                yield row, m.group(1)
            else:
                block, start = [m.group(1)], row
    if block:
        yield start, " ".join(block)
    doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    for key in ("description", "randomization", "success"):
        if isinstance(doc.get(key), str):
            yield 0, doc[key]


def _descriptions(node, path=""):
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "description" and isinstance(v, str):
                yield path, v
            else:
                yield from _descriptions(v, f"{path}/{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _descriptions(v, f"{path}[{i}]")


def _all_texts():
    for path in sorted((ROOT / "insertionctl").rglob("*.py")) + sorted((ROOT / "bench").glob("*.py")):
        for line, text in _python_texts(path):
            yield f"{path.relative_to(ROOT)}:{line}", text
    for path in sorted(SHIPPED.rglob("*.yaml")):
        for line, text in _yaml_texts(path):
            yield f"{path.relative_to(ROOT)}:{line}", text
    for name, doc in (("task", schema.json_schema()), ("cell", cellfile.cell_schema()),
                      ("recipe", recipe.RecipeDoc.model_json_schema())):
        for where, text in _descriptions(doc):
            yield f"{name} schema {where or '/'}", text


def test_no_comment_docstring_or_description_quotes_a_result():
    found = [f"{where}: {hit!r}" for where, text in _all_texts() if (hit := quotes_a_result(text))]
    assert not found, "move these figures into docs/decisions/ and give the reason only:\n" + "\n".join(found)


@pytest.mark.parametrize("text", [
    "the yaw error stayed at the predict-the-mean level with it (measured: 6.2 deg vs 1.6 deg "
    "without, 300 steps at 32 px)",
    "with them usb's yaw was not learned even on the training rows (held-out 3.25 deg against "
    "3.45 for the mean), without them it fell to 1.32 deg",
    "(README, Architecture: measured on square_peg, 90/100 -> 100/100 inserted at 5 mm / 5 deg)",
    "With `carry` one draw served the whole run, and one usb network inserted 19/50 at one eval "
    "seed and 50/50 at the next.",
    "On square_peg it takes the yaw error on unseen data from 0.74 to 0.41-0.51 deg.",
    "what the world did before (measured: 0.03 mm apart after two earlier iterations)",
    "sharp against chamfered, x1.16 slower per simulated second",
    "the default training took 341 s on 2 cores",
    "Channels-last convolutions: about 20% faster for batch-1 CPU inference.",
    "The default recipe: trains in about 6 minutes on 2 CPU cores at 64 px.",
])
def test_detector_flags_results(text):
    assert quotes_a_result(text)


@pytest.mark.parametrize("text", [
    "The error is clipped at 10 mm, so the force is bounded by K times it.",
    "Entry chamfer, default 0.5 mm; 0 for a sharp edge.",
    "Wrist camera resolution, 64 px.",
    "the paper's 97.5%, as a fraction of integers: 195/200 meets it exactly",
    "The learned policy succeeds in at least 97.5% of trials on every seed.",
    "lowered by R / Delta_Z per step, and by at most 60% of what is left above the floor",
    "AdamW learning rate (cosine decay to 5% over the steps).",
    "Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z "
    "and 0..10 mm in height around the hole.",
    "Targets: 150 iterations <= 60 s with W = 1; inference p50 <= 8 ms at 64 px on 2 cores.",
    "With L_final = (X0, z0, Theta0), iteration i draws p_X^0 ~ N(X0, r0).",
])
def test_detector_accepts_specifications(text):
    assert quotes_a_result(text) is None
