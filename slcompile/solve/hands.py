"""Posed hands, many at once: the batched form of :func:`slcompile.solve.arm.hand_pose`, and
the hand points the solver uses (:func:`hand_points`) for the body model
(:class:`slcompile.solve.body.BodyModel`).

A dictionary needs some 900 distinct hands (handshape x side x finger-movement curl); posing
them one by one costs a call of the joint limits and a walk down the fingers each.  Here all
hands of one side go through one :func:`~slcompile.body.apply_limits` call and one walk, with
the same arithmetic per hand as the single forms.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from slcompile.body.limits import apply_limits, quaternion_from_euler, quaternion_multiply
from slcompile.body.skeleton import Skeleton
from slcompile.lexicon.handshapes import Handshape, joint_rotations, load_handshapes
from slcompile.solve.arm import FINGERS, _side_prefix, hand_axes
from slcompile.solve.kinematics import matrix_from_q_wxyz
from slcompile.solve.quaternions import any_of_four

IDENTITY = (1.0, 0.0, 0.0, 0.0)
SKIN_M = 0.012
"""How far the palm's surface lies from the line through the wrist and the knuckles."""


def posed_hands(skeleton: Skeleton, side: str, requests: Sequence[tuple[str, float]]
                ) -> list[tuple[dict[str, np.ndarray], int]]:
    """Per (handshape key, curl degrees): the finger and thumb rotations through the limits
    and how many of them the limits changed (as :func:`~slcompile.solve.arm.hand_pose`)."""
    shapes = load_handshapes()
    for shape, _ in requests:
        if shape not in shapes:
            raise KeyError(f"no handshape {shape!r} in the handshape lexicon")
    wanted = [wanted_rotations(shapes[shape], side, skeleton, curl) for shape, curl in requests]
    joints: dict[str, list[int]] = {}
    for number, rotations in enumerate(wanted):
        for joint in rotations:
            joints.setdefault(joint, []).append(number)
    asked = {joint: np.array([wanted[n][joint] for n in rows]) for joint, rows in joints.items()}
    limited, _ = apply_limits(asked, skeleton)
    out: list[tuple[dict[str, np.ndarray], int]] = [({}, 0) for _ in requests]
    for joint, rows in joints.items():
        changed = any_of_four(limited[joint] != asked[joint])
        for row, n in enumerate(rows):
            rotations, count = out[n]
            rotations[joint] = limited[joint][row]
            out[n] = (rotations, count + int(changed[row]))
    return [({j: rotations[j] for j in wanted[n]}, count)
            for n, (rotations, count) in enumerate(out)]


def wanted_rotations(shape: Handshape, side: str, skeleton: Skeleton, curl: float = 0.0
                     ) -> dict[str, np.ndarray]:
    """The finger and thumb rotations a handshape asks for (before the limits), the four
    fingers bent ``curl`` degrees further (shared among their three joints; a finger
    movement)."""
    rotations = joint_rotations(shape, side, skeleton)
    if curl:
        prefix = _side_prefix(side)
        sign = 1.0 if side == "right" else -1.0  # flexion is +z on the right (mirrored)
        curled = [f"{prefix}{finger}{part}" for finger in FINGERS for part in ("1", "2", "3")]
        bend = quaternion_from_euler(np.radians([[0.0, 0.0, sign * curl / 3]]), "xyz")
        bases = np.array([rotations.get(joint, IDENTITY) for joint in curled], float)
        rotations.update(zip(curled, quaternion_multiply(np.broadcast_to(bend, bases.shape),
                                                         bases)))
    return rotations


KEPT_OUT_JOINTS = ("thumb1", "thumb2", "thumb3", "index1", "pinky1")
"""Joint centres of the hand (no prefix) that are kept out of the body but never touch: the
thumb's joints and the knuckles at the hand's two edges.  With the palm toward the chest the
thumb's base lies nearer the body than the palm's centre (in BOARD's stroke along the chest
it was the one point inside the torso)."""


def hand_points(skeleton: Skeleton, side: str, below_wrist, rotations: Sequence[dict]
                ) -> list[dict[str, np.ndarray]]:
    """The named points of each posed hand (``rotations``) that the solver places and keeps
    out of the body, relative to the wrist, in the wrist's frame (= world axes at rest):
    the wrist, the palm's surface, the knuckles and the back of the fingers, the hand's
    little-finger side, the five tips and the joints of ``KEPT_OUT_JOINTS``.  Walks down
    ``below_wrist`` ((joint, parent, rest offset), parents first) for all hands at once."""
    prefix = _side_prefix(side)
    count = len(rotations)
    wrist = prefix + "wrist"
    position = {wrist: np.zeros((count, 3))}
    frame = {wrist: np.tile(np.eye(3), (count, 1, 1))}
    for name, parent, offset in below_wrist:
        position[name] = position[parent] + frame[parent] @ offset
        local = [r.get(name) for r in rotations]
        if all(q is None for q in local):
            frame[name] = frame[parent]
            continue
        matrices = matrix_from_q_wxyz(np.array([IDENTITY if q is None else q for q in local],
                                               float))
        frame[name] = frame[parent] @ matrices
    _, palm_axis = hand_axes(skeleton, side)
    knuckles = np.mean([position[f"{prefix}{f}1"] for f in FINGERS], axis=0)
    palm = 0.5 * (position[f"{prefix}middle1"] + position[f"{prefix}middle0"])
    points = {
        "wrist": np.zeros((count, 3)),
        "palm": palm + SKIN_M * palm_axis,
        "knuckles": np.mean([position[f"{prefix}{f}2"] for f in FINGERS], axis=0),
        "fingers_back": knuckles - SKIN_M * palm_axis,
        "hand_side": position[f"{prefix}pinky1"] + 0.5 * (
            position[f"{prefix}pinky1"] - position[f"{prefix}ring1"]),
    }
    for digit in ("thumb", *FINGERS):
        points[f"{digit}_tip"] = position[f"{prefix}{digit}_tip"]
    for joint in KEPT_OUT_JOINTS:
        points[joint] = position[prefix + joint]
    return [{name: values[n] for name, values in points.items()} for n in range(count)]
