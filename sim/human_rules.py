"""The simulated human's rules as a schema: when a rule fires and what the human does then.

A scenario's ``human:`` list is checked against :class:`HumanRuleFile`
when the scenario loads (with the scene's parts in the validation
context), before any physics starts; :mod:`sim.human` runs the rules.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, TypeAdapter, ValidationInfo, field_validator, model_validator

from architecture.messages import RESOLUTIONS
from kit.schema import Bounds, Name, Problem, Schema, number

#: each action and the arguments it takes (required ones first in the tuple, see REQUIRED_ARGS)
ACTION_ARGS = {"take_from_gripper": ("xyz",), "move_part": ("xyz",), "put_back": ("xyz",), "take_away": ("xyz",),
               "hand_over": (), "place": (), "hold": ()}
REQUIRED_ARGS = {"move_part": ("xyz",)}
ACTIONS = tuple(ACTION_ARGS)
EVENTS = ("step", "resolution", "issue")
TIMES = Bounds(1, 20, whole=True)  # how often one rule may fire
STEP = Bounds(0, 8, whole=True)
XY = Bounds(-5.0, 5.0)  # m from the robot


def _part_of_scene(part: str, info: ValidationInfo) -> str:
    parts = (info.context or {}).get("parts")
    if parts is not None and part not in parts:
        raise ValueError(f"{part!r} is not a part of the scene; use one of {', '.join(parts)}")
    return part


class WhenFile(Schema):
    """When a rule fires: a step of a part's PickAndPlace, or a resolution or issue about the part."""

    object: Name = Field(description="the part whose behaviour or messages trigger the rule")
    event: Literal[EVENTS] = Field("step", description="`step` (the behaviour reaches `step`), `resolution` "
                                   "(the dialogue resolved with `resolution`) or `issue` (the fault `issue` was raised)")
    step: STEP.typed(optional=True, description="with event `step`: the step, 0-8")
    resolution: Literal[RESOLUTIONS] | None = Field(None, description="with event `resolution`: which one")
    issue: Name | None = Field(None, description="with event `issue`: the fault's name")

    _in_scene = field_validator("object")(_part_of_scene)

    @model_validator(mode="after")
    def _event_named(self) -> "WhenFile":
        if getattr(self, self.event) is None:
            raise Problem((self.event,), f"missing; event {self.event} needs it")
        return self


class HumanRuleFile(Schema):
    """One thing the simulated human does, e.g. `{when: {object: pink_bar, step: 5}, do: take_from_gripper}`."""

    when: WhenFile = Field(description="what triggers it")
    do: Literal[ACTIONS] = Field(description="the action: " + ", ".join(ACTIONS))
    part: Name | None = Field(None, description="the part acted on (default: `when.object`)")
    times: TIMES.typed(default=1, description="how often the rule may fire")
    xyz: list[number(XY)] | None = Field(None, min_length=2, max_length=3, description="for take_from_gripper, "
                                         "move_part (required), put_back, take_away: where to, [x, y] or [x, y, z], m")

    _in_scene = field_validator("part")(_part_of_scene)

    @model_validator(mode="after")
    def _arguments_fit_the_action(self) -> "HumanRuleFile":
        if self.xyz is not None and "xyz" not in ACTION_ARGS[self.do]:
            raise Problem(("xyz",), f"{self.do} takes no xyz; remove it")
        for name in REQUIRED_ARGS.get(self.do, ()):
            if getattr(self, name) is None:
                raise Problem((name,), f"missing; {self.do} needs it")
        return self


HumanRules = TypeAdapter(list[HumanRuleFile])


