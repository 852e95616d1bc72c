"""Capability interface of the sweet-pepper paper's swing cutter on a stepper lead-screw slide.

Paper: seeds/002_39f0fad5e9b63951.txt, section III.A and Figs. 2-4: "The shearing module is installed
on top of the stepper motor lead screw slide table and is controlled by a relay to start and stop. It
moves forward and backward, utilizing a stepping motor." The slide carries the swinging knife forward
beside the gripper's jaws to the clamped peduncle; the relay runs the knife for a cut; the slide
brings it back. When the harvest fails "the swinging knife will cease operation".

Conventions every implementation keeps:

* ``extend()`` and ``retract()`` move the slide to its forward or back end; ``cut()`` switches the
  relay on for one stroke of the knife (out and back), which then switches itself off; ``stop()``
  switches the relay off and halts the slide where it is;
* commands return at once (non-blocking); ``state()`` is polled each tick.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from enum import StrEnum


class CutterState(StrEnum):
    """Where the cutter is. CUTTING wins over the slide's motion; DONE is a finished stroke with the
    slide still where the stroke was made."""

    RETRACTED = "retracted"
    EXTENDING = "extending"
    EXTENDED = "extended"
    CUTTING = "cutting"
    DONE = "done"
    RETRACTING = "retracting"
    STOPPED = "stopped"
    """The slide halted between its ends (``stop()``), relay off."""


class Cutter(ABC):
    """A knife on a slide: extend, cut, retract, state."""

    @property
    @abstractmethod
    def travel_m(self) -> float:
        """The slide's stroke from retracted to extended, metres."""

    @abstractmethod
    def extend(self) -> None:
        """Start moving the slide to its forward end. Returns at once."""

    @abstractmethod
    def retract(self) -> None:
        """Switch the relay off and start moving the slide back. Returns at once."""

    @abstractmethod
    def cut(self) -> None:
        """Switch the relay on for one stroke of the knife wherever the slide is. Returns at once."""

    @abstractmethod
    def stop(self) -> None:
        """Relay off and slide halted now."""

    @abstractmethod
    def state(self) -> CutterState:
        """The cutter's state now."""

    @abstractmethod
    def slide_position_m(self) -> float:
        """How far the slide is out from its back end, metres (0 = retracted)."""

    @abstractmethod
    def relay_on(self) -> bool:
        """True while the knife's relay is on (the knife is swinging)."""

    @property
    @abstractmethod
    def strokes(self) -> int:
        """Knife strokes completed since the start."""
