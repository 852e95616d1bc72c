"""Load a YAML mission and check all of it before the first tick.

``load_mission(path)`` reads the tree file and its includes, substitutes ``$params``, expands
subtrees, checks every node kind, attribute, leaf parameter and port, and the blackboard data flow.
It reports every problem in one pass as a ``ConfigError`` whose problems carry ``FILE:LINE:COL``
locations; nothing is built until the whole mission is valid.

The result, a ``Mission``, holds a tree of ``NodeSpec`` that ``harvest_bt.build`` turns into
py_trees behaviours (once per run).
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harvest_bt.errors import ConfigError, Location, Problem
from harvest_bt.kinds import ATTRIBUTE_NAMES, COMPOSITE, DECORATOR, KINDS, SUBTREE, Kind
from harvest_bt.leaf import Binding
from harvest_bt.registry import REGISTRY, LeafSpec, Registry
from harvest_bt.typecheck import TypeMismatch, coerce, field_types, required_fields, type_name
from harvest_bt.yamlsrc import LocDict, LocList, load_file, location_of, parse_scalar

TREE_KEYS = ("tree", "description", "robot", "scenario", "params", "include", "subtrees", "root")
SUBTREE_KEYS = ("params", "root", "description")
_BLACKBOARD_REF = re.compile(r"^\{([A-Za-z_/][A-Za-z0-9_/.\-]*)\}$")
_PARAM_REF = re.compile(r"^\$([A-Za-z_][A-Za-z0-9_]*)$")


@dataclass
class NodeSpec:
    """One checked node: what it is, its attributes, children, and for a leaf its params and ports."""

    kind: str
    name: str
    loc: Location
    attrs: dict[str, Any] = field(default_factory=dict)
    children: list[NodeSpec] = field(default_factory=list)
    leaf: LeafSpec | None = None
    params: Any = None
    bindings: dict[str, Binding] = field(default_factory=dict)
    port_locs: dict[str, Location] = field(default_factory=dict)
    path: str = ""

    def walk(self):
        yield self
        for child in self.children:
            yield from child.walk()


@dataclass
class Mission:
    """A validated mission, ready to build and run."""

    name: str
    file: str
    root: NodeSpec
    description: str = ""
    robot: str | None = None
    scenario: str | None = None
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def requires(self) -> set[str]:
        """Robot capabilities the mission's leaves need."""
        return {cap for node in self.root.walk() if node.leaf for cap in node.leaf.cls.capabilities(node.params)}

    def node_count(self) -> int:
        return sum(1 for _ in self.root.walk())


def did_you_mean(word: str, options: Any) -> str:
    close = difflib.get_close_matches(str(word), [str(o) for o in options], n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _unknown_keys(doc: LocDict, allowed: tuple[str, ...], what: str) -> list[Problem]:
    return [
        Problem(doc.key_loc(key), f"unknown key '{key}' in {what}{did_you_mean(key, allowed)}")
        for key in doc
        if key not in allowed
    ]


@dataclass
class _Subtree:
    name: str
    file: str
    loc: Location
    params: dict[str, Any]
    param_locs: dict[str, Location]
    root: Any
    library: dict[str, _Subtree]  # what the defining file can see


@dataclass
class _Scope:
    """The ``$name`` values visible inside a tree or subtree body."""

    values: dict[str, Any]
    owner: str  # "the tree" or "subtree 'x'"


class MissionLoader:
    """One pass over a mission file: collect every problem, then raise or return the Mission."""

    def __init__(self, registry: Registry = REGISTRY) -> None:
        self.registry = registry
        self.problems: list[Problem] = []
        self._files: dict[Path, dict[str, _Subtree]] = {}

    # -- entry point -------------------------------------------------------------------------------
    def load(self, path: str | Path, overrides: dict[str, str] | None = None) -> Mission:
        file = str(path)
        doc = load_file(path)
        if not isinstance(doc, LocDict):
            raise ConfigError(Problem(Location(file, 1, 1), "a tree file must be a mapping with 'tree' and 'root'"))
        self.problems += _unknown_keys(doc, TREE_KEYS, "a tree file")
        for key in ("tree", "root"):
            if key not in doc:
                self.problems.append(Problem(doc.loc, f"missing required key '{key}'"))
        for key in ("tree", "description", "robot", "scenario"):
            if key in doc and not isinstance(doc[key], str):
                self.problems.append(Problem(doc.value_loc(key), f"'{key}' must be a string"))
        params = self._mission_params(doc, overrides or {})
        library = self._library(Path(path), doc, stack=())
        root = None
        if "root" in doc:
            root = self._node(doc["root"], doc.value_loc("root"), _Scope(params, "the tree"), library, ())
        if root is not None:
            assign_paths(root)
            self._check_data_flow(root)
        if self.problems:
            raise ConfigError(self.problems)
        return Mission(
            name=doc["tree"], file=file, root=root, description=doc.get("description", ""),
            robot=doc.get("robot"), scenario=doc.get("scenario"), params=params,
        )

    # -- parameters ----------------------------------------------------------------------------------
    def _mission_params(self, doc: LocDict, overrides: dict[str, str]) -> dict[str, Any]:
        raw = doc.get("params", LocDict())
        if not isinstance(raw, dict):
            self.problems.append(Problem(doc.value_loc("params"), "'params' must be a mapping of name: value"))
            return {}
        params = dict(raw)
        where = doc.key_loc("params") if "params" in doc else doc.loc
        for key, text in overrides.items():
            if key not in params:
                known = ", ".join(params) or "none"
                self.problems.append(Problem(where, f"--set {key}={text}: the tree has no parameter '{key}'"
                                             f"{did_you_mean(key, params)} (parameters: {known})"))
                continue
            try:
                value = parse_scalar(text, location_of(raw, key))
                params[key] = _same_type(value, params[key])
            except TypeMismatch as exc:
                self.problems.append(Problem(location_of(raw, key), f"--set {key}={text}: {exc} (the type of "
                                             f"params.{key})"))
            except ConfigError as exc:
                self.problems += exc.problems
        return params

    def _substitute(self, value: Any, where: Location, scope: _Scope) -> tuple[Any, bool]:
        """Replace ``$name`` (whole values, also inside lists and mappings). Returns (value, ok)."""
        if isinstance(value, str):
            match = _PARAM_REF.match(value)
            if not match:
                return value, True
            name = match.group(1)
            if name in scope.values:
                return scope.values[name], True
            known = ", ".join(scope.values) or "none"
            self.problems.append(Problem(where, f"undefined parameter '${name}'{did_you_mean(name, scope.values)}"
                                         f" ({scope.owner} defines: {known})"))
            return None, False
        if isinstance(value, list):
            items = [self._substitute(v, location_of(value, i, where), scope) for i, v in enumerate(value)]
            return [v for v, _ in items], all(ok for _, ok in items)
        if isinstance(value, dict):
            items = {k: self._substitute(v, location_of(value, k, where), scope) for k, v in value.items()}
            return {k: v for k, (v, _) in items.items()}, all(ok for _, ok in items.values())
        return value, True

    # -- includes and subtrees -----------------------------------------------------------------------
    def _library(self, path: Path, doc: LocDict, stack: tuple[Path, ...]) -> dict[str, _Subtree]:
        """The subtrees a file may use: its own and those of the files it includes."""
        resolved = path.resolve()
        if resolved in self._files:
            return self._files[resolved]
        stack = stack + (resolved,)
        library: dict[str, _Subtree] = {}
        for inc_path, inc_loc in self._includes(path, doc):
            if inc_path.resolve() in stack:
                chain = " -> ".join(p.name for p in stack + (inc_path.resolve(),))
                self.problems.append(Problem(inc_loc, f"include cycle: {chain}"))
                continue
            inc_doc = self._read_include(inc_path, inc_loc)
            if inc_doc is not None:
                self._merge(library, self._library(inc_path, inc_doc, stack))
        own = self._own_subtrees(str(path), doc, library)
        self._merge(library, own)
        self._files[resolved] = library
        return library

    def _includes(self, path: Path, doc: LocDict) -> list[tuple[Path, Location]]:
        includes = doc.get("include", [])
        if not isinstance(includes, list) or not all(isinstance(i, str) for i in includes):
            self.problems.append(Problem(doc.value_loc("include"), "'include' must be a list of file paths"))
            return []
        return [(path.parent / inc, location_of(includes, i)) for i, inc in enumerate(includes)]

    def _read_include(self, path: Path, where: Location) -> LocDict | None:
        if not path.is_file():
            self.problems.append(Problem(where, f"included file not found: {path}"))
            return None
        try:
            doc = load_file(path)
        except ConfigError as exc:
            self.problems += exc.problems
            return None
        if not isinstance(doc, LocDict):
            self.problems.append(Problem(Location(str(path), 1, 1), "an included file must be a mapping"))
            return None
        self.problems += _unknown_keys(doc, TREE_KEYS, "a tree file")
        return doc

    def _own_subtrees(self, file: str, doc: LocDict, library: dict[str, _Subtree]) -> dict[str, _Subtree]:
        raw = doc.get("subtrees", LocDict())
        if not isinstance(raw, LocDict):
            self.problems.append(Problem(doc.value_loc("subtrees"), "'subtrees' must be a mapping of name: subtree"))
            return {}
        own: dict[str, _Subtree] = {}
        for name, body in raw.items():
            where = raw.key_loc(name)
            if not isinstance(body, LocDict) or "root" not in body:
                self.problems.append(Problem(where, f"subtree '{name}' must be a mapping with 'root'"))
                continue
            self.problems += _unknown_keys(body, SUBTREE_KEYS, f"subtree '{name}'")
            params = body.get("params", LocDict())
            if not isinstance(params, LocDict):
                self.problems.append(Problem(body.value_loc("params"), "subtree 'params' must be a mapping"))
                params = LocDict()
            own[name] = _Subtree(name, file, where, dict(params), {k: params.value_loc(k) for k in params},
                                 body["root"], library)
        for sub in own.values():
            sub.library = {**library, **own}
        return own

    def _merge(self, into: dict[str, _Subtree], new: dict[str, _Subtree]) -> None:
        for name, sub in new.items():
            other = into.get(name)
            if other is not None and other is not sub:
                self.problems.append(Problem(sub.loc, f"subtree '{name}' is also defined at {other.loc}"))
            else:
                into[name] = sub

    # -- nodes ---------------------------------------------------------------------------------------
    def _node(self, raw: Any, where: Location, scope: _Scope, library: dict[str, _Subtree],
              stack: tuple[str, ...]) -> NodeSpec | None:
        if not isinstance(raw, LocDict):
            got = "a list" if isinstance(raw, list) else repr(raw)
            self.problems.append(Problem(where, f"a node must be a mapping with one kind key, got {got}"))
            return None
        kind_name = self._kind_key(raw)
        if kind_name is None:
            return None
        kind = KINDS.get(kind_name)
        leaf = None if kind else self.registry.get(kind_name)
        attrs = self._attributes(raw, kind_name, kind, scope, set(raw) - ATTRIBUTE_NAMES - {kind_name})
        default_name = raw[kind_name] if kind and kind.family == SUBTREE and isinstance(raw[kind_name], str) else kind_name
        node = NodeSpec(kind_name, attrs.pop("name", default_name), raw.key_loc(kind_name), attrs)
        content, content_loc = raw[kind_name], raw.value_loc(kind_name)
        if leaf is not None:
            self._leaf(node, leaf, content, content_loc, scope)
        elif kind.family == COMPOSITE:
            self._composite(node, content, content_loc, scope, library, stack)
        elif kind.family == DECORATOR:
            self._decorator(node, content, content_loc, scope, library, stack)
        else:
            self._subtree(node, content, content_loc, raw, scope, library, stack)
        return node

    def _kind_key(self, raw: LocDict) -> str | None:
        """The node's one kind key. Beside a known kind, other unknown keys are unknown attributes."""
        keys = [k for k in raw if k not in ATTRIBUTE_NAMES]
        known = [k for k in keys if k in KINDS or self.registry.get(k) is not None]
        if not keys:
            self.problems.append(Problem(raw.loc, "a node needs one kind key (sequence, selector, retry, "
                                         "subtree, a leaf name, ...), found only attributes"))
            return None
        if len(known) > 1:
            self.problems.append(Problem(raw.key_loc(known[1]), f"a node has exactly one kind key, found "
                                         f"{len(known)}: {', '.join(repr(k) for k in known)}; split it into "
                                         "separate nodes or indent the child under its parent"))
            return None
        if not known:
            options = list(KINDS) + self.registry.names()
            self.problems.append(Problem(raw.key_loc(keys[0]),
                                         f"unknown node kind '{keys[0]}'{did_you_mean(keys[0], options)}"))
            return None
        for key in keys:
            if key != known[0]:
                self.problems.append(Problem(raw.key_loc(key), f"unknown attribute '{key}' on '{known[0]}'"
                                             f"{did_you_mean(key, ATTRIBUTE_NAMES)}"))
        return known[0]

    def _attributes(self, raw: LocDict, kind_name: str, kind: Kind | None, scope: _Scope,
                    reported: set[str]) -> dict[str, Any]:
        declared = {a.name: a for a in (kind.attributes if kind else ())}
        attrs: dict[str, Any] = {}
        for key in raw:
            if key == kind_name or key in reported:
                continue
            value, ok = self._substitute(raw[key], raw.value_loc(key), scope)
            if key == "name":
                if not isinstance(value, str) or not value or "/" in value:
                    self.problems.append(Problem(raw.value_loc(key), "'name' must be a non-empty string without '/'"))
                else:
                    attrs["name"] = value
                continue
            if key not in declared:
                allowed = ", ".join(["name", *declared])
                self.problems.append(Problem(raw.key_loc(key), f"attribute '{key}' is not allowed on "
                                             f"'{kind_name}' (allowed: {allowed})"))
                continue
            if ok:
                attrs[key] = self._attribute_value(declared[key], value, raw.value_loc(key))
        for attr in declared.values():
            if attr.required and attr.name not in raw:
                self.problems.append(Problem(raw.key_loc(kind_name), f"'{kind_name}' needs the attribute "
                                             f"'{attr.name}' ({type_name(attr.type)}): {attr.description}"))
        return attrs

    def _attribute_value(self, attr: Any, value: Any, where: Location) -> Any:
        if attr.name == "params":
            if not isinstance(value, dict):
                self.problems.append(Problem(where, "'params' must be a mapping of name: value"))
            return value
        try:
            value = coerce(value, attr.type)
        except TypeMismatch as exc:
            self.problems.append(Problem(where, f"attribute '{attr.name}': {exc}"))
            return None
        if isinstance(value, (int, float)) and not isinstance(value, bool) and value <= 0:
            self.problems.append(Problem(where, f"attribute '{attr.name}' must be positive, got {value}"))
        return value

    def _composite(self, node: NodeSpec, content: Any, where: Location, scope: _Scope,
                   library: dict[str, _Subtree], stack: tuple[str, ...]) -> None:
        if not isinstance(content, LocList):
            self.problems.append(Problem(where, f"'{node.kind}' needs a list of child nodes"))
            return
        if not content:
            self.problems.append(Problem(where, f"'{node.kind}' has no children: a composite needs at least one"))
        for index, child in enumerate(content):
            spec = self._node(child, content.item_loc(index), scope, library, stack)
            if spec is not None:
                node.children.append(spec)

    def _decorator(self, node: NodeSpec, content: Any, where: Location, scope: _Scope,
                   library: dict[str, _Subtree], stack: tuple[str, ...]) -> None:
        if isinstance(content, LocList):
            if len(content) != 1:
                self.problems.append(Problem(where, f"decorator '{node.kind}' needs exactly one child, "
                                             f"got {len(content)}"))
                return
            content, where = content[0], content.item_loc(0)
        if content is None:
            self.problems.append(Problem(where, f"decorator '{node.kind}' needs exactly one child, got none"))
            return
        spec = self._node(content, where, scope, library, stack)
        if spec is not None:
            node.children.append(spec)

    def _subtree(self, node: NodeSpec, content: Any, where: Location, raw: LocDict, scope: _Scope,
                 library: dict[str, _Subtree], stack: tuple[str, ...]) -> None:
        if not isinstance(content, str):
            self.problems.append(Problem(where, "'subtree' takes the name of a subtree"))
            return
        sub = library.get(content)
        if sub is None:
            known = ", ".join(sorted(library)) or "none"
            self.problems.append(Problem(where, f"unknown subtree '{content}'{did_you_mean(content, library)}"
                                         f" (available: {known})"))
            return
        key = f"{sub.file}:{sub.name}"
        if key in stack:
            self.problems.append(Problem(where, f"subtree '{content}' uses itself: "
                                         f"{' -> '.join(s.split(':')[-1] for s in stack + (key,))}"))
            return
        values = dict(sub.params)
        given = node.attrs.pop("params", None) or {}
        given_locs = raw.get("params")
        for name, value in given.items():
            at = location_of(given_locs, name, where)
            if name not in sub.params:
                key_at = given_locs.key_loc(name) if isinstance(given_locs, LocDict) else at
                self.problems.append(Problem(key_at, f"subtree '{content}' has no parameter '{name}'"
                                             f"{did_you_mean(name, sub.params)} (parameters: "
                                             f"{', '.join(sub.params) or 'none'})"))
                continue
            try:
                values[name] = _same_type(value, sub.params[name])
            except TypeMismatch as exc:
                self.problems.append(Problem(at, f"subtree parameter '{name}': {exc}"))
        body = self._node(sub.root, sub.loc, _Scope(values, f"subtree '{content}'"), sub.library, stack + (key,))
        if body is not None:
            node.children.append(body)

    # -- leaves --------------------------------------------------------------------------------------
    def _leaf(self, node: NodeSpec, leaf: LeafSpec, content: Any, where: Location, scope: _Scope) -> None:
        node.leaf = leaf
        if content is None:
            content = LocDict()
            content.loc, content.key_locs, content.value_locs = where, {}, {}
        if not isinstance(content, LocDict):
            self.problems.append(Problem(where, f"leaf '{node.kind}' takes a mapping of parameters, "
                                         f"got {type(content).__name__}"))
            return
        types_ = field_types(leaf.params)
        ports = leaf.ports
        values: dict[str, Any] = {}
        before = len(self.problems)
        for key, raw_value in content.items():
            at = content.value_loc(key)
            value, ok = self._substitute(raw_value, at, scope)
            if not ok:
                continue
            if key in types_:
                try:
                    values[key] = coerce(value, types_[key])
                except TypeMismatch as exc:
                    self.problems.append(Problem(at, f"parameter '{key}' of '{node.kind}': {exc}"))
            elif key in ports:
                self._port(node, ports[key], value, at)
            else:
                options = list(types_) + list(ports)
                self.problems.append(Problem(content.key_loc(key), f"unknown parameter '{key}' for leaf "
                                             f"'{node.kind}'{did_you_mean(key, options)} (takes: "
                                             f"{', '.join(options) or 'nothing'})"))
        if self._missing(node, leaf, content) or len(self.problems) > before:
            return
        try:
            node.params = leaf.params(**values)
        except (TypeError, ValueError) as exc:  # a Params.__post_init__ range check
            self.problems.append(Problem(node.loc, f"leaf '{node.kind}': {exc}"))

    def _port(self, node: NodeSpec, port: Any, value: Any, at: Location) -> None:
        match = _BLACKBOARD_REF.match(value) if isinstance(value, str) else None
        if match:
            node.bindings[port.name] = Binding(key=match.group(1))
            node.port_locs[port.name] = at
            return
        if port.direction != "in":
            self.problems.append(Problem(at, f"port '{port.name}' of '{node.kind}' is an output: bind it to a "
                                         f"blackboard entry like '{{{port.name}}}'"))
            return
        try:
            node.bindings[port.name] = Binding(literal=coerce(value, port.type))
        except TypeMismatch as exc:
            self.problems.append(Problem(at, f"port '{port.name}' of '{node.kind}': {exc}"))

    def _missing(self, node: NodeSpec, leaf: LeafSpec, content: LocDict) -> bool:
        """Report missing required parameters and ports; True if any is missing."""
        types_ = field_types(leaf.params)
        before = len(self.problems)
        for name in sorted(required_fields(leaf.params) - set(content)):
            self.problems.append(Problem(node.loc, f"leaf '{node.kind}' is missing parameter '{name}' "
                                         f"({type_name(types_[name])})"))
        for port in leaf.ports.values():
            if port.required and port.name not in content:
                self.problems.append(Problem(node.loc, f"leaf '{node.kind}' is missing port '{port.name}' "
                                             f"({port.direction}, {type_name(port.type)}): {port.description}"))
        return len(self.problems) > before

    # -- data flow -------------------------------------------------------------------------------------
    def _check_data_flow(self, root: NodeSpec) -> None:
        reads: list[tuple[str, Location, NodeSpec]] = []
        written: set[str] = set()
        for node in root.walk():
            if node.leaf is None or node.params is None:
                continue
            locs = node.port_locs
            port_of_key = {b.key: n for n, b in node.bindings.items() if b.key is not None}
            for key, direction in node.leaf.cls.blackboard_keys(node.params, node.bindings):
                plain = key.lstrip("/")
                if direction in ("out", "inout"):
                    written.add(plain)
                else:
                    reads.append((plain, locs.get(port_of_key.get(key), node.loc), node))
        for key, where, node in reads:
            if key not in written:
                self.problems.append(Problem(where, f"blackboard entry '{key}' is read by '{node.path}' but no "
                                             f"leaf writes it and no 'set' provides it"))


def _same_type(value: Any, default: Any) -> Any:
    """Check a parameter override against the type of the declared default (int fits float)."""
    if default is None:
        return value
    annotation = float if isinstance(default, float) else type(default)
    return coerce(value, annotation)


def assign_paths(root: NodeSpec) -> None:
    """Give every node its path: names from the root joined by '/', '#2', '#3' for same-name siblings."""
    root.path = root.name
    stack = [root]
    while stack:
        node = stack.pop()
        seen: dict[str, int] = {}
        for child in node.children:
            seen[child.name] = seen.get(child.name, 0) + 1
            if seen[child.name] > 1:
                child.name = f"{child.name}#{seen[child.name]}"
            child.path = f"{node.path}/{child.name}"
            stack.append(child)


def load_mission(path: str | Path, overrides: dict[str, str] | None = None,
                 registry: Registry = REGISTRY) -> Mission:
    """Load and validate a mission file; raise ConfigError listing every problem."""
    return MissionLoader(registry).load(path, overrides)
