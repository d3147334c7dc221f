"""The JSON Schema of manipulation calls, generated from the registry (if/then per manipulation)."""

from __future__ import annotations

from typing import Any

from .registry import MANIPULATIONS, Param

# "1.5/deg2": dots per square degree of visual angle.
DENSITY_PATTERN = r"^\s*(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?\s*/\s*deg2\s*$"


def _param_schema(p: Param) -> dict[str, Any]:
    if p.kind == "angle":
        s: dict[str, Any] = {"$ref": "#/$defs/angle"}
    elif p.kind == "region":
        positive = {"type": "number", "exclusiveMinimum": 0}
        s = {"type": "array", "prefixItems": [positive, positive], "minItems": 2, "maxItems": 2}
    elif p.kind == "density":
        s = {"type": "string", "pattern": DENSITY_PATTERN, "maxLength": 100}
    elif p.kind == "choice":
        s = {"enum": list(p.choices)}
    else:
        s = {"type": "integer" if p.kind in ("whole", "seed") else "number"}
        for key, value in (("minimum", p.minimum), ("exclusiveMinimum", p.exclusive_minimum), ("maximum", p.maximum)):
            if value is not None:
                s[key] = value
    s["description"] = p.doc
    if p.default is not None:
        s["default"] = p.default
    return s


def manipulation_call() -> dict[str, Any]:
    branches = []
    for m in MANIPULATIONS.values():
        props: dict[str, Any] = {"op": {"const": m.name}}
        props.update({p.name: _param_schema(p) for p in m.params})
        branches.append(
            {
                "if": {"properties": {"op": {"const": m.name}}, "required": ["op"]},
                "then": {
                    "description": f"{m.doc} Source: {m.citation}",
                    "properties": props,
                    "required": ["op", *[p.name for p in m.params if p.required]],
                    "additionalProperties": False,
                },
            }
        )
    return {
        "description": "A manipulation as a table: {op = 'scramble', seed = 7}.",
        "type": "object",
        "required": ["op"],
        "properties": {"op": {"enum": list(MANIPULATIONS)}},
        "allOf": branches,
    }


def manipulations_list() -> dict[str, Any]:
    return {
        "description": "Manipulations applied in order (docs/format.md §7.4): strings such as 'scramble(seed=7)' or tables {op = 'scramble', seed = 7}.",
        "type": "array",
        "items": {"anyOf": [{"type": "string"}, {"$ref": "#/$defs/manipulation_call"}]},
    }
