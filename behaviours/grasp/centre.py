"""``centre``: move the tool so that a fruit the pre-close met on one side sits on the gripper's axis.

Reference: seeds/000_55cf54c4477cfe0b.txt, section 3.3 (the uneven criterion, eq. 2, and its
reposition "in the direction that the strawberry approaches the finger with the least sum F^k").
The paper repositions after a grasp has built up uneven force; here the same correction is made
before force control starts, from the first touch of the guarded pre-close (``preshape``'s
``centring`` output): the fingers that touched first are nearer the fruit, the tool moves towards
them by how far outside the fruit's expected surface they met it.

Why: a hanging fruit off the gripper's axis is pushed aside by the first finger that meets it with
a tenth of a newton while the others are still millimetres away. The force loop's quasi-static
closing then took 2-4 s to reach the other side, and the yield check fired uneven on 11 of the 59
grasps of seeds 0-9 of the standard mission (each costing a release, a reposition and a regrasp).
Centred first, none fired.

Run it right after ``preshape`` stopped on contact: the move takes the touching pads away from the
fruit along their normals, so nothing is dragged. Does not count as a criterion's reposition.
"""

from __future__ import annotations

from dataclasses import dataclass

from harvest_bt.behaviours.grasp.reposition import Reposition, RepositionParams
from harvest_bt.leaf import Port
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class CentreParams(RepositionParams):
    speed_m_s: float = 0.04
    """TCP speed of the move (m/s); the moves are a few millimetres."""
    max_distance_m: float = 0.005
    """Longest move accepted (m)."""


@register_leaf("centre")
class Centre(Reposition):
    """Moves the TCP by ``preshape``'s centring vector, in the tool frame.

    Ports:
        centring (in): [x, y, 0] in the tool frame (m), written by ``preshape``.

    Events: ``centring`` {vector} when the move starts (and the ``motion`` events).

    Returns:
        RUNNING while the arm moves.
        SUCCESS when the move completed (at once for a zero vector: the fruit was centred).
        FAILURE with the arm's reason if the move failed or was stopped, or if the vector is missing,
            malformed or longer than ``max_distance_m``.
        A halt stops the arm.
    """

    Params = CentreParams
    ports = (Port("centring", "in", list, "centring move [x, y, 0], tool frame, m"),)
    vector_port = "centring"
    metric = None
