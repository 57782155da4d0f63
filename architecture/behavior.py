"""The interface a world implements so that the tree can drive it.

A leaf owns one :class:`Behavior`.  The tree calls ``potential`` every
cycle (so utilities follow the world), ``start`` when the leaf is granted
the arm, ``step`` once per cycle while it runs and is not paused, ``resolve``
when a fault's dialogue ends with the robot or both carrying on, and
``reset`` on ``robot_retry``.  A behaviour never blocks and never claims
success it did not reach: a motion it cannot finish is a fault or
``FAILURE`` (with ``failure`` saying why).

Faults do not go through the behaviour at all: whatever watches it (the
robot's fault monitor) publishes them on ``<node>/issue``, and the tree
only listens there.  So the same tree drives a behaviour in its own
process or one whose robot lives elsewhere (:mod:`architecture.remote`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from enum import Enum
from typing import Callable

from .messages import Issue

ReportIssue = Callable[[Issue], None]


class Status(Enum):
    IDLE = "idle"
    RUNNING = "running"
    SUCCESS = "success"
    FAILURE = "failure"


class Behavior(ABC):
    """One executable skill acting on one object, e.g. PickAndPlace(pink_bar)."""

    #: the resource the behaviour needs exclusively while it runs
    resource: str = "right_arm"

    def __init__(self, object_name: str) -> None:
        self.object_name = object_name
        #: where the behaviour is in its plan (a fault names the step it struck at)
        self.step_index = 0
        #: why the last ``step`` returned FAILURE ("" otherwise)
        self.failure = ""

    @abstractmethod
    def potential(self) -> float:
        """Utility of running now: finite, >= 0, recomputed from the world."""

    @abstractmethod
    def start(self) -> None:
        """Begin a new attempt."""

    @abstractmethod
    def step(self) -> Status:
        """Advance one control cycle and say where the behaviour stands."""

    @abstractmethod
    def resolve(self, resolution: str) -> None:
        """A paused fault was resolved with the robot carrying on
        (``robot_finish`` or ``collab_finish``)."""

    @abstractmethod
    def reset(self) -> None:
        """Abandon the attempt (``robot_retry``): release the arm, forget progress."""

    def stop(self) -> None:
        """The human finished the job (``human_finish``); the robot lets go."""
        self.reset()
