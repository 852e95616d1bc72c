"""YAML with source positions: every mapping and list remembers where its keys and items are.

Trees, robot profiles and scenarios are all read through ``load_file`` so that each problem found
later can name the file, line and column of the key or value at fault. Only YAML's safe schema is
used: no Python tags, nothing is ever evaluated.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from harvest_bt.errors import ConfigError, Location, Problem

_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class LocDict(dict):
    """A mapping from YAML that knows where it, each key and each value start."""

    loc: Location
    key_locs: dict[Any, Location]
    value_locs: dict[Any, Location]

    def key_loc(self, key: Any) -> Location:
        return self.key_locs.get(key, self.loc)

    def value_loc(self, key: Any) -> Location:
        return self.value_locs.get(key, self.loc)


class LocList(list):
    """A list from YAML that knows where it and each item start."""

    loc: Location
    item_locs: list[Location]

    def item_loc(self, index: int) -> Location:
        return self.item_locs[index] if index < len(self.item_locs) else self.loc


def location_of(container: Any, key: Any = None, default: Location | None = None) -> Location:
    """The location of ``container[key]`` (or of the container itself when key is None)."""
    if isinstance(container, LocDict):
        return container.loc if key is None else container.value_loc(key)
    if isinstance(container, LocList):
        return container.loc if key is None else container.item_loc(key)
    return default or Location("<unknown>")


def _mark(file: str, node: yaml.Node) -> Location:
    return Location(file, node.start_mark.line + 1, node.start_mark.column + 1)


class _Builder:
    def __init__(self, file: str, text: str) -> None:
        self.file = file
        self.loader = _Loader(text)
        self.problems: list[Problem] = []

    def build(self, node: yaml.Node) -> Any:
        if isinstance(node, yaml.MappingNode):
            return self._mapping(node)
        if isinstance(node, yaml.SequenceNode):
            items = LocList(self.build(child) for child in node.value)
            items.loc = _mark(self.file, node)
            items.item_locs = [_mark(self.file, child) for child in node.value]
            return items
        return self.loader.construct_object(node, deep=True)

    def _mapping(self, node: yaml.MappingNode) -> LocDict:
        self.loader.flatten_mapping(node)
        out = LocDict()
        out.loc, out.key_locs, out.value_locs = _mark(self.file, node), {}, {}
        for key_node, value_node in node.value:
            key = self.build(key_node)
            if isinstance(key, (dict, list)):
                self.problems.append(Problem(_mark(self.file, key_node), "a mapping key must be a scalar"))
                continue
            if key in out:
                self.problems.append(Problem(_mark(self.file, key_node), f"duplicate key '{key}'"))
                continue
            out[key] = self.build(value_node)
            out.key_locs[key] = _mark(self.file, key_node)
            out.value_locs[key] = _mark(self.file, value_node)
        return out


def load_text(text: str, file: str = "<string>") -> Any:
    """Parse one YAML document with positions; raise ConfigError with every problem found."""
    builder = _Builder(file, text)
    try:
        node = builder.loader.get_single_node()
        data = builder.build(node) if node is not None else None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = Location(file, mark.line + 1, mark.column + 1) if mark else Location(file)
        what = exc.problem or exc.context or "invalid YAML"
        raise ConfigError(Problem(where, f"YAML syntax error: {what}")) from None
    except yaml.YAMLError as exc:
        raise ConfigError(Problem(Location(file), f"YAML error: {exc}")) from None
    finally:
        builder.loader.dispose()
    if builder.problems:
        raise ConfigError(builder.problems)
    return data


def load_file(path: str | Path) -> Any:
    """Read and parse a YAML file with positions; a missing file is a located ConfigError."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(Problem(Location(str(path)), f"cannot read file: {exc.strerror}")) from None
    return load_text(text, str(path))


def parse_scalar(text: str, where: Location) -> Any:
    """Parse a command-line value (``--set k=v``) as a YAML flow value: 5.5, true, [8, 12], name."""
    try:
        return yaml.load(text, Loader=_Loader) if text.strip() else ""
    except yaml.YAMLError as exc:
        raise ConfigError(Problem(where, f"cannot parse value {text!r}: {exc}")) from None
