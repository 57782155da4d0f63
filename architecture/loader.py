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
from typing import Annotated, Callable, Iterable, Literal, Union

from pydantic import Field, ValidationInfo, field_validator, model_validator
from pydantic_core import PydanticCustomError

from kit.errors import InputError
from kit.schema import Name, Schema, Text, load
from .nodes import And, Leaf, Node, Or, Then

GOAL_TYPES = {"THEN": Then, "AND": And, "OR": Or}
LEAF_TYPE = "leaf"

BehaviorFactory = Callable[[str], object]


class TreeError(InputError):
    """A tree file that cannot be used; the message says where and why."""


# -- the schema -------------------------------------------------------------------

class _Named(Schema):
    name: Name = Field(description="the node's name, unique in the tree; also part of its topics on the bus")

    @field_validator("name")
    @classmethod
    def _unique(cls, name: str, info: ValidationInfo) -> str:
        seen = (info.context or {}).get("names")
        if seen is not None:
            if name in seen:
                raise ValueError(f"{name!r} is used twice; names must be unique in a tree")
            seen.add(name)
        return name


class LeafFile(_Named):
    """A behaviour node: the robot does ``behavior`` with ``object``."""

    type: Literal["leaf"] = Field(description="`leaf`")
    behavior: str = Field(description="the behaviour the world supplies for this leaf (`PickAndPlace`)")
    object: Name = Field(description="the part of the scene the behaviour acts on")

    @model_validator(mode="before")
    @classmethod
    def _no_children(cls, data):
        if isinstance(data, dict) and "children" in data:
            raise PydanticCustomError("leaf_children", "a leaf has no children; make it a THEN, AND or OR node instead")
        return data

    @field_validator("behavior")
    @classmethod
    def _known_behaviour(cls, behavior: str, info: ValidationInfo) -> str:
        known = (info.context or {}).get("behaviors")
        if known is not None and behavior not in known:
            raise ValueError(f"unknown behaviour {behavior!r}; known: {', '.join(sorted(known))}")
        return behavior

    @field_validator("object")
    @classmethod
    def _in_scene(cls, obj: str, info: ValidationInfo) -> str:
        objects = (info.context or {}).get("objects")
        if objects is not None and obj not in objects:
            raise ValueError(f"{obj!r} is not a part of the scene; use one of {', '.join(sorted(objects))}")
        return obj


class GoalFile(_Named):
    """A goal node: THEN runs its children in order, AND all of them in any order, OR exactly one."""

    type: Literal["THEN", "AND", "OR"] = Field(description="`THEN`, `AND` or `OR`")
    children: list["NodeFile"] = Field(min_length=1, max_length=10_000, description="the child nodes (at least one)")


NodeFile = Annotated[Union[LeafFile, GoalFile], Field(discriminator="type")]
GoalFile.model_rebuild()


class TreeFile(Schema):
    """A task tree (`data/trees/eket.yaml`): THEN / AND / OR goal nodes over behaviour leaves."""

    name: Text | None = Field(None, description="the tree's name (default: the file's name)")
    description: Text = Field("", description="what the task is, for people")
    root: NodeFile = Field(description="the top node")


# -- what the rest of the code uses ----------------------------------------------------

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
    """A tree file checked against :class:`TreeFile` (and, given them, the scene's ``objects``)."""
    path = Path(path)
    context = {"behaviors": set(behaviors), "objects": None if objects is None else set(objects), "names": set()}
    tree = load(TreeFile, path, "tree file", TreeError, context)
    return TreeSpec(name=tree.name or path.stem, root=_spec(tree.root), path=path)


def _spec(node: LeafFile | GoalFile) -> NodeSpec:
    if isinstance(node, LeafFile):
        return NodeSpec(LEAF_TYPE, node.name, behavior=node.behavior, object=node.object)
    return NodeSpec(node.type, node.name, children=[_spec(child) for child in node.children])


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
