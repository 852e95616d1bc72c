"""Check YAML values against the type hints of leaf and driver parameters.

Only the types a YAML file can express are supported: bool, int, float, str, None, Literal, unions
(``X | None``), ``list[T]``, ``tuple[T, ...]``, fixed tuples, ``dict[str, T]`` and Any. An int is
accepted where a float is declared (``6`` for ``6.0``); nothing else is converted, so ``"6"`` for a
float is an error rather than a surprise at run time.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from typing import Any, Literal, TypeVar

T = TypeVar("T")


class TypeMismatch(Exception):
    """A value does not fit the declared type; the message says what was expected."""


def type_name(annotation: Any) -> str:
    """A short readable name for a type hint: ``float``, ``list[float]``, ``'A' | 'B'``."""
    origin = typing.get_origin(annotation)
    if annotation is Any:
        return "any"
    if annotation is type(None):
        return "null"
    if origin is Literal:
        return " | ".join(repr(a) for a in typing.get_args(annotation))
    if origin in (typing.Union, types.UnionType):
        return " | ".join(type_name(a) for a in typing.get_args(annotation))
    if origin in (list, tuple, dict):
        args = typing.get_args(annotation)
        inner = ", ".join("..." if a is Ellipsis else type_name(a) for a in args)
        return f"{origin.__name__}[{inner}]" if args else origin.__name__
    return getattr(annotation, "__name__", str(annotation))


def _describe(value: Any) -> str:
    kind = {bool: "bool", int: "int", float: "float", str: "str", list: "list", dict: "mapping"}
    name = next((n for t, n in kind.items() if isinstance(value, t)), type(value).__name__)
    if value is None:
        return "null"
    text = repr(value)
    return f"{name} {text if len(text) <= 30 else text[:27] + '...'}"


def coerce(value: Any, annotation: Any) -> Any:
    """Return ``value`` as the declared type, or raise TypeMismatch saying what was expected."""
    origin = typing.get_origin(annotation)
    if annotation is Any:
        return value
    if origin is Literal:
        if value in typing.get_args(annotation) and not isinstance(value, bool):
            return value
        raise TypeMismatch(f"expected one of {type_name(annotation)}, got {_describe(value)}")
    if origin in (typing.Union, types.UnionType):
        for option in typing.get_args(annotation):
            try:
                return coerce(value, option)
            except TypeMismatch:
                continue
        raise TypeMismatch(f"expected {type_name(annotation)}, got {_describe(value)}")
    if origin in (list, tuple):
        return _coerce_sequence(value, annotation, origin)
    if origin is dict:
        return _coerce_dict(value, annotation)
    return _coerce_scalar(value, annotation)


def _coerce_scalar(value: Any, annotation: Any) -> Any:
    if annotation is type(None) and value is None:
        return None
    if annotation is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if annotation is int and isinstance(value, int) and not isinstance(value, bool):
        return value
    if annotation in (bool, str) and isinstance(value, annotation):
        return value
    if annotation in (list, tuple, dict) and isinstance(value, (list, dict)):
        generic = {list: list[Any], tuple: tuple[Any, ...], dict: dict[str, Any]}[annotation]
        return coerce(value, generic)
    raise TypeMismatch(f"expected {type_name(annotation)}, got {_describe(value)}")


def _coerce_sequence(value: Any, annotation: Any, origin: type) -> Any:
    if not isinstance(value, (list, tuple)):
        raise TypeMismatch(f"expected {type_name(annotation)}, got {_describe(value)}")
    args = typing.get_args(annotation) or (Any, Ellipsis)
    if origin is list:
        item_types = [args[0]] * len(value)
    elif len(args) == 2 and args[1] is Ellipsis:
        item_types = [args[0]] * len(value)
    else:
        if len(args) != len(value):
            raise TypeMismatch(f"expected {type_name(annotation)} ({len(args)} items), got {len(value)} items")
        item_types = list(args)
    items = []
    for index, (item, item_type) in enumerate(zip(value, item_types)):
        try:
            items.append(coerce(item, item_type))
        except TypeMismatch as exc:
            raise TypeMismatch(f"item {index}: {exc}") from None
    return origin(items)


def _coerce_dict(value: Any, annotation: Any) -> dict:
    if not isinstance(value, dict):
        raise TypeMismatch(f"expected {type_name(annotation)}, got {_describe(value)}")
    key_type, value_type = typing.get_args(annotation) or (str, Any)
    out = {}
    for key, item in value.items():
        try:
            out[coerce(key, key_type)] = coerce(item, value_type)
        except TypeMismatch as exc:
            raise TypeMismatch(f"entry {key!r}: {exc}") from None
    return out


def field_types(params_cls: type) -> dict[str, Any]:
    """The resolved type hints of a parameters dataclass, in field order."""
    hints = typing.get_type_hints(params_cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(params_cls)}


def required_fields(params_cls: type) -> set[str]:
    missing = dataclasses.MISSING
    return {
        f.name
        for f in dataclasses.fields(params_cls)
        if f.default is missing and f.default_factory is missing  # type: ignore[misc]
    }


def json_schema(annotation: Any) -> dict[str, Any]:
    """A JSON Schema fragment for a type hint (for ``harvest-bt schema``)."""
    origin = typing.get_origin(annotation)
    if annotation is Any:
        return {}
    if origin is Literal:
        return {"enum": list(typing.get_args(annotation))}
    if origin in (typing.Union, types.UnionType):
        return {"anyOf": [json_schema(a) for a in typing.get_args(annotation)]}
    if origin in (list, tuple):
        args = [a for a in typing.get_args(annotation) if a is not Ellipsis]
        return {"type": "array", "items": json_schema(args[0]) if len(set(args)) == 1 else {}}
    if origin is dict or annotation is dict:
        return {"type": "object"}
    simple = {bool: "boolean", int: "integer", float: "number", str: "string", type(None): "null"}
    return {"type": simple[annotation]} if annotation in simple else {}


def dataclass_from_mapping(cls: type[T], values: Mapping[str, Any] | T | None, what: str) -> T:
    """A crop's ``Layout`` (or ``ModelParams``) from a scenario mapping; lists become tuples."""
    if values is None:
        return cls()
    if isinstance(values, cls):
        return values
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(f"unknown {what} keys {unknown}; known: {sorted(known)}")
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})
