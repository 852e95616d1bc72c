"""A JSON Schema of the tree format, built from the node kinds and the leaf registry.

Editors that understand JSON Schema (VS Code's YAML extension, for one) use it to complete and
check tree files: ``harvest-bt schema > harvest-bt.schema.json``.
"""

from __future__ import annotations

from typing import Any

from harvest_bt.kinds import COMPOSITE, DECORATOR, KINDS, NAME_ATTRIBUTE
from harvest_bt.registry import REGISTRY, Registry
from harvest_bt.typecheck import field_types, json_schema, required_fields

_NODE = {"$ref": "#/$defs/node"}
_PARAM_REF = {"type": "string", "pattern": "^\\$[A-Za-z_][A-Za-z0-9_]*$", "description": "a $parameter"}


def _or_param(schema: dict[str, Any]) -> dict[str, Any]:
    """Any value may instead be a ``$name`` parameter reference, substituted at load time."""
    return {"anyOf": [schema, _PARAM_REF]} if schema else {}


def _node_schema(kind: str, content: dict[str, Any], attributes: dict[str, Any], required: list[str],
                 description: str) -> dict[str, Any]:
    return {
        "type": "object",
        "description": description,
        "properties": {kind: content, "name": json_schema(NAME_ATTRIBUTE.type), **attributes},
        "required": [kind, *required],
        "additionalProperties": False,
    }


def _kind_schemas() -> list[dict[str, Any]]:
    out = []
    for kind in KINDS.values():
        attributes = {a.name: {**_or_param(json_schema(a.type)), "description": a.description}
                      for a in kind.attributes}
        required = [a.name for a in kind.attributes if a.required]
        if kind.family == COMPOSITE:
            content = {"type": "array", "items": _NODE, "minItems": 1}
        elif kind.family == DECORATOR:
            content = {"anyOf": [_NODE, {"type": "array", "items": _NODE, "minItems": 1, "maxItems": 1}]}
        else:
            content = {"type": "string", "description": "the subtree's name"}
        out.append(_node_schema(kind.name, content, attributes, required, kind.description))
    return out


def _leaf_schemas(registry: Registry) -> list[dict[str, Any]]:
    out = []
    for spec in registry.specs():
        props = {name: _or_param(json_schema(t)) for name, t in field_types(spec.params).items()}
        for port in spec.ports.values():
            props[port.name] = {"description": f"{port.direction} port ({port.description}): '{{key}}'"
                                + (" or a literal" if port.direction == "in" else "")}
        required = sorted(required_fields(spec.params)) + [p.name for p in spec.ports.values() if p.required]
        content = {"type": ["object", "null"], "properties": props, "additionalProperties": False}
        if required:
            content["required"] = required
        out.append(_node_schema(spec.name, content, {}, [], spec.summary))
    return out


def tree_schema(registry: Registry = REGISTRY) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a tree file for the leaves registered now."""
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "harvest_bt tree",
        "type": "object",
        "properties": {
            "tree": {"type": "string"},
            "description": {"type": "string"},
            "robot": {"type": "string"},
            "scenario": {"type": "string"},
            "params": {"type": "object"},
            "include": {"type": "array", "items": {"type": "string"}},
            "subtrees": {"type": "object", "additionalProperties": {
                "type": "object",
                "properties": {"params": {"type": "object"}, "description": {"type": "string"}, "root": _NODE},
                "required": ["root"], "additionalProperties": False}},
            "root": _NODE,
        },
        "required": ["tree", "root"],
        "additionalProperties": False,
        "$defs": {"node": {"oneOf": _kind_schemas() + _leaf_schemas(registry)}},
    }
