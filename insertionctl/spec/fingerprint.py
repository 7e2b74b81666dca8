"""A resolved spec as plain JSON, and its content hash.

Artifacts (datasets, checkpoints, runs) carry the hash so that a stale artifact is detected:
it covers every resolved SI value, not the YAML text, so comments and key order do not count
and neither does where the file lives (`source`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json

from insertionctl.spec.task import TaskSpec


# Fields added after artifacts were made, left out while empty (or at their default), so the hash of a spec that
# does not use them (and the caches keyed on it) stays what it was.
_LATER_EMPTY = {"holes": ("lobes", "posts"), "pins": ("lobes", "bores")}
_LATER_DEFAULT = {"segments": 16}


def spec_dict(spec: TaskSpec) -> dict:
    """Every resolved field, SI units, tuples as lists; `source` left out."""
    d = dataclasses.asdict(spec)
    d.pop("source", None)
    for name in ("tilt_limit", "unload_every", "face_search"):  # added later: off (None), Algorithm 2 as before
        if name in d["execution"] and d["execution"][name] is None:
            d["execution"].pop(name)
    # added later: without a post below the face both values act alike, so those specs keep their hash
    if spec.socket.post_top_depth == 0.0:
        d["execution"].pop("engaged_from", None)
    if d["socket"].get("chamfer") == 0.0:  # added later: a spec without a bevel keeps its hash
        d["socket"].pop("chamfer")
    for section in ("collection", "evaluation"):  # added later: left out while off, keeping the hash
        for name in ("lighting", "obstacles", "grasp_yaws", "grasp_yaw", "board_motion"):
            if d[section].get(name, 0) is None:
                d[section].pop(name)
    # added later: keys made before it (at "grasp", its first default) hold, and without grasp yaws it changes nothing
    if "grasp_yaws" not in d["collection"] or d["collection"].get("grasp_yaws_centre") == "grasp":
        d["collection"].pop("grasp_yaws_centre", None)
    for section, key in (("socket", "holes"), ("plug", "pins")):
        for item in d[section][key]:
            for name in _LATER_EMPTY[key]:
                if not item.get(name):
                    item.pop(name, None)
            for name, default in _LATER_DEFAULT.items():
                if item.get(name) == default:
                    item.pop(name, None)
    return d


def canonical_json(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def content_hash(obj) -> str:
    """sha256 of the canonical JSON of `obj`, first 16 hex digits."""
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:16]


def spec_hash(spec: TaskSpec) -> str:
    return content_hash(spec_dict(spec))


# How a policy executes and is evaluated, and the prose, do not change one collected sample:
# editing them must not re-collect or retrain.
NOT_IN_SCENE = ("description", "randomization", "success", "tags", "execution", "evaluation")


def scene_hash(spec: TaskSpec) -> str:
    """Hash of what the simulated world and its collected data depend on."""
    d = spec_dict(spec)
    for key in NOT_IN_SCENE:
        d.pop(key, None)
    return content_hash(d)
