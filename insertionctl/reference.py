"""Generated parts of the docs: the field reference of the three YAML kinds (task, recipe,
cell), rendered from the JSON schemas the loaders validate against, and the README's headline
table, copied from the benchmark report. So neither can drift from its source.

A page holds each generated text between two markers; `python -m insertionctl.reference
README.md docs/*.md` rewrites those blocks in place, and a test fails when one is out of date.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

KINDS = ("task", "recipe", "cell", "experiment")
BEGIN = "<!-- BEGIN GENERATED: {kind} fields (python -m insertionctl.reference docs/*.md) -->"
END = "<!-- END GENERATED: {kind} fields -->"
_BLOCK = re.compile(r"<!-- BEGIN GENERATED: (\w+) fields[^>]*-->\n.*?<!-- END GENERATED: \1 fields -->", re.S)
_HEADLINE = re.compile(r"(<!-- BEGIN GENERATED: headline \((?P<src>[^)]+)\) -->\n).*?(<!-- END GENERATED: headline -->)", re.S)


def schema_of(kind: str) -> dict:
    """The JSON schema the loader of `kind` validates against."""
    if kind == "task":
        from insertionctl.spec.schema import json_schema

        return json_schema()
    if kind == "cell":
        from insertionctl.cellfile import cell_schema

        return cell_schema()
    if kind == "recipe":
        from insertionctl.learn.recipe import RecipeDoc

        return RecipeDoc.model_json_schema()
    if kind == "experiment":
        from insertionctl.experiment import ExperimentDoc

        return ExperimentDoc.model_json_schema()
    raise ValueError(f"unknown kind {kind!r}; one of {', '.join(KINDS)}")


def _def_name(ref: str) -> str:
    return ref.rsplit("/", 1)[-1]


def _number(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def _range(p: dict) -> str:
    lo = ("≥ " + _number(p["minimum"])) if "minimum" in p else ("> " + _number(p["exclusiveMinimum"])) \
        if "exclusiveMinimum" in p else ""
    hi = ("≤ " + _number(p["maximum"])) if "maximum" in p else ("< " + _number(p["exclusiveMaximum"])) \
        if "exclusiveMaximum" in p else ""
    return ", ".join(x for x in (lo, hi) if x)


class _Renderer:
    def __init__(self, schema: dict):
        self.defs = schema.get("$defs", {})
        self.sections: list[tuple[str, dict]] = []  # (path, object schema), first path reaching it
        self.anchor: dict[str, str] = {}  # def name -> path of its section

    def _link(self, name: str, path: str) -> str:
        if name not in self.anchor:
            self.anchor[name] = path
            self.sections.append((path, self.defs[name]))
        return f"[`{self.anchor[name]}`](#{_slug(self.anchor[name])})"

    def type_of(self, p: dict, path: str) -> str:
        if "$ref" in p:
            return self._link(_def_name(p["$ref"]), path)
        if "oneOf" in p or "anyOf" in p:
            options = p.get("oneOf") or p.get("anyOf")
            kinds = [o for o in options if o.get("type") != "null"]
            text = " or ".join(self.type_of(o, path if len(kinds) == 1 else
                                            f"{path} ({self._kind(o)})") for o in kinds)
            return text + (" or null" if len(kinds) < len(options) else "")
        if "const" in p:
            return f"`{p['const']}`"
        if "enum" in p:
            return " \\| ".join(f"`{v}`" for v in p["enum"])
        t = p.get("type", "any")
        if t == "array":
            item = self.type_of(p.get("items", {}), path + "[]")
            n_min, n_max = p.get("minItems"), p.get("maxItems")
            if n_min is not None and n_min == n_max:
                return f"[{item} × {n_min}]"
            bound = f", at most {n_max}" if n_max is not None else ""
            bound += f", at least {n_min}" if n_min else ""
            return f"list of {item}{bound}"
        r = _range(p)
        return f"{t} ({r})" if r else t

    def _kind(self, option: dict) -> str:
        if "$ref" in option:
            d = self.defs[_def_name(option["$ref"])]
            kind = d.get("properties", {}).get("kind", {})
            return kind.get("const") or d.get("title", "")
        return option.get("type", "")

    def table(self, path: str, obj: dict) -> list[str]:
        rows = ["| field | type | default | description |", "|---|---|---|---|"]
        required = set(obj.get("required", []))
        for name, p in obj.get("properties", {}).items():
            sub = f"{path}.{name}" if path else name
            default = "required" if name in required else \
                f"`{json.dumps(p['default'])}`" if "default" in p else "optional"
            desc = (p.get("description") or "").replace("|", "\\|").replace("\n", " ")
            rows.append(f"| `{name}` | {self.type_of(p, sub)} | {default} | {desc} |")
        return rows

    def render(self, schema: dict, kind: str) -> str:
        out = [f"### `{kind}` (top level)", ""]
        if schema.get("description"):
            out += [schema["description"], ""]
        out += self.table("", schema) + [""]
        i = 0
        while i < len(self.sections):  # sections found while rendering append themselves
            path, obj = self.sections[i]
            out += [f"### `{path}`", ""]
            if obj.get("description"):
                out += [" ".join(obj["description"].split()), ""]
            out += self.table(path, obj) + [""]
            i += 1
        return "\n".join(out).rstrip() + "\n"


def _slug(path: str) -> str:
    return re.sub(r"[^a-z0-9 _-]", "", path.lower()).replace(" ", "-")


def render(kind: str) -> str:
    """The markdown field reference of `kind`: one table per object, headed by its YAML path."""
    schema = schema_of(kind)
    return _Renderer(schema).render(schema, kind)


def block(kind: str) -> str:
    return f"{BEGIN.format(kind=kind)}\n{render(kind)}{END.format(kind=kind)}"


def first_table(markdown: str) -> str:
    """The first markdown table in `markdown` (its consecutive `|` lines)."""
    lines, found = [], False
    for line in markdown.splitlines():
        if line.startswith("|"):
            lines.append(line)
            found = True
        elif found:
            break
    return "\n".join(lines) + "\n" if lines else ""


def refresh(text: str, root: Path = Path(".")) -> str:
    """`text` with every generated block rendered again; a headline block's source path is
    relative to `root`."""
    text = _BLOCK.sub(lambda m: block(m.group(1)), text)
    return _HEADLINE.sub(lambda m: m.group(1) + first_table((root / m.group("src")).read_text(encoding="utf-8"))
                         + m.group(3), text)


def main(argv: list[str]) -> int:
    for name in argv:
        path = Path(name)
        text = path.read_text(encoding="utf-8")
        new = refresh(text, Path("."))
        if new != text:
            path.write_text(new, encoding="utf-8")
            print(f"updated {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
