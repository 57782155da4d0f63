"""Task trees from YAML files, validated with errors that name file, line
and node.

    name: eket
    root:
      type: THEN
      name: cabinet
      children:
        - {type: leaf, name: green_leg, behavior: PickAndPlace, object: green_leg}
        - ...

A leaf's ``behavior`` names a behaviour factory that the world supplies
(``PickAndPlace`` in the PR2 world and in the dry run), so the tree file
never hard-codes anything of the world.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

from kit.errors import InputError
from .nodes import And, Leaf, Node, Or, Then
from kit.validation import unknown_field
from kit.yaml_lines import fields, line_of, load_yaml_with_lines

GOAL_TYPES = {"THEN": Then, "AND": And, "OR": Or}
LEAF_TYPE = "leaf"
NODE_FIELDS = {"type", "name", "children", "behavior", "object"}
TOP_FIELDS = {"name", "description", "root"}

BehaviorFactory = Callable[[str], object]


class TreeError(InputError):
    """A tree file that cannot be used; the message says where and why."""


@dataclass
class NodeSpec:
    """The validated description of one node, before any behaviour exists."""

    type: str
    name: str
    line: int | None = None
    children: list["NodeSpec"] = field(default_factory=list)
    behavior: str = ""
    object: str = ""

    def walk(self):
        yield self
        for child in self.children:
            yield from child.walk()

    def leaves(self) -> list["NodeSpec"]:
        return [spec for spec in self.walk() if spec.type == LEAF_TYPE]


@dataclass
class TreeSpec:
    name: str
    root: NodeSpec
    path: Path | None = None


def load_tree_spec(path: str | Path, behaviors: Iterable[str] = ("PickAndPlace",), objects: Iterable[str] | None = None) -> TreeSpec:
    path = Path(path)
    data = load_yaml_with_lines(path, "tree file")
    return parse_tree_spec(data, path, set(behaviors), None if objects is None else set(objects))


def parse_tree_spec(data: object, path: Path, behaviors: set[str], objects: set[str] | None = None) -> TreeSpec:
    if not isinstance(data, dict) or "root" not in data:
        raise TreeError(f"{path}: a tree file is a mapping with a 'root' node (and an optional 'name'); see data/trees/eket.yaml")
    unknown = unknown_field(fields(data), TOP_FIELDS)
    if unknown is not None:
        raise TreeError(f"{path}: unknown top-level field {unknown!r}; allowed: {', '.join(sorted(TOP_FIELDS))}")
    parser = _SpecParser(path, behaviors, objects)
    root = parser.node(data["root"], where="root")
    return TreeSpec(name=str(data.get("name", path.stem)), root=root, path=path)


class _SpecParser:
    def __init__(self, path: Path, behaviors: set[str], objects: set[str] | None) -> None:
        self.path = path
        self.behaviors = behaviors
        self.objects = objects
        self.seen: dict[str, int | None] = {}

    def fail(self, line: int | None, node: str, message: str) -> TreeError:
        where = f"{self.path}:{line}" if line else str(self.path)
        return TreeError(f"{where}: node {node!r}: {message}")

    def node(self, data: object, where: str) -> NodeSpec:
        if not isinstance(data, dict):
            raise TreeError(f"{self.path}: {where}: a node is a mapping with 'type' and 'name', got {type(data).__name__}")
        line = line_of(data)
        values = fields(data)
        name = values.get("name")
        if name is None or name == "":
            raise self.fail(line, where, "missing 'name'; give every node a unique name")
        if not isinstance(name, str):
            raise self.fail(line, where, f"'name' must be a string, not {name!r}")
        unknown = unknown_field(values, NODE_FIELDS)
        if unknown is not None:
            raise self.fail(line, name, f"unknown field {unknown!r}; allowed: {', '.join(sorted(NODE_FIELDS))}")
        if name in self.seen:
            raise self.fail(line, name, f"duplicate name (first used on line {self.seen[name]}); names must be unique")
        self.seen[name] = line
        kind = values.get("type")
        if not isinstance(kind, str):
            raise self.fail(line, name, f"'type' must be one of THEN, AND, OR, leaf, not {kind!r}")
        if kind in GOAL_TYPES:
            return self.goal(values, name, line)
        if kind == LEAF_TYPE:
            return self.leaf(values, name, line)
        raise self.fail(line, name, f"unknown node type {kind!r}; use one of THEN, AND, OR, leaf")

    def goal(self, values: dict, name: str, line: int | None) -> NodeSpec:
        children = values.get("children")
        if not isinstance(children, list) or not children:
            raise self.fail(line, name, f"{values['type']} node without children; give it a non-empty 'children' list")
        for extra in ("behavior", "object"):
            if extra in values:
                raise self.fail(line, name, f"a {values['type']} goal node takes no {extra!r}; only leaves have one")
        spec = NodeSpec(values["type"], name, line)
        spec.children = [self.node(child, where=f"{name}.children[{i}]") for i, child in enumerate(children)]
        return spec

    def leaf(self, values: dict, name: str, line: int | None) -> NodeSpec:
        if values.get("children"):
            raise self.fail(line, name, "a leaf has no children; make it a THEN, AND or OR node instead")
        behavior = values.get("behavior")
        if not isinstance(behavior, str) or behavior not in self.behaviors:
            raise self.fail(line, name, f"unknown behaviour {behavior!r}; known: {', '.join(sorted(self.behaviors))}")
        obj = values.get("object")
        if not isinstance(obj, str) or not obj:
            raise self.fail(line, name, "missing 'object'; name the part this leaf acts on")
        if self.objects is not None and obj not in self.objects:
            raise self.fail(line, name, f"object {obj!r} is not in the scene; known: {', '.join(sorted(self.objects))}")
        return NodeSpec(LEAF_TYPE, name, line, behavior=behavior, object=obj)


def build_tree(spec: TreeSpec | NodeSpec, factories: dict[str, BehaviorFactory] | None = None,
               behavior_of: Callable[[NodeSpec], object] | None = None) -> Node:
    """Nodes with live behaviours, one per leaf, from a validated spec: made
    by the factory named by the leaf's behaviour (given the object), or by
    ``behavior_of`` (given the whole leaf, e.g. to name it on the bus)."""
    node_spec = spec.root if isinstance(spec, TreeSpec) else spec
    if node_spec.type == LEAF_TYPE:
        behavior = behavior_of(node_spec) if behavior_of else factories[node_spec.behavior](node_spec.object)
        return Leaf(node_spec.name, behavior, node_spec.behavior, node_spec.object)
    children = [build_tree(child, factories, behavior_of) for child in node_spec.children]
    return GOAL_TYPES[node_spec.type](node_spec.name, children)
