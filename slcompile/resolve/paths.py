"""Movement symbols as strokes: the arrow's path in metres on the body, its turns and finger
motions (``lexicon/README-symbols.md``, "The arrow's own frame" and "Path shapes").

A path shape is drawn in the arrow's own frame (u to the right of the arrow, v along it, w out
of its plane), in units of the arrow's size; :func:`arrow_frame` maps that frame onto the body
for the arrow's plane and written direction, and :func:`stroke_of` samples the shape into a
:class:`~slcompile.ir.plan.Stroke`.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from slcompile.ir.phonology import Movement
from slcompile.ir.plan import Stroke
from slcompile.lexicon.movements import FingerMovement, MovementTemplate, load_movements
from slcompile.lexicon.variants import standard_direction

PATH_SAMPLES = 16
"""Samples of one pass of a travelling path (the solver keys the hand at each)."""
FINGER_CURL_DEGREES = {"squeeze": 35.0, "flick": -45.0, "hinge": 40.0, "hinge_close": 40.0,
                       "hinge_open": -40.0, "scissors": 25.0, "squeeze_flick": 35.0,
                       "finger_contact": 25.0}
"""How far a finger movement bends the fingers (negative: they start bent and open), chosen so
the motion is visible; the lexicon names the motion, not its angle."""
_FLOOR_PLANES = ("floor", "hits_ceiling", "hits_floor")


def arrow_frame(plane: str, angle: float, mirrored: bool, tilt: float = 0.0
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The arrow frame's u, v, w as avatar-space unit vectors for a written direction
    ``angle`` (degrees counter-clockwise from the top of the page)."""
    a = math.radians(angle)
    s, c = math.sin(a), math.cos(a)
    if plane in _FLOOR_PLANES:
        v = np.array([s, 0.0, c])
        u = np.array([-c, 0.0, s])
        w = np.array([0.0, 1.0, 0.0])
    else:
        v = np.array([s, c, 0.0])
        u = np.array([-c, s, 0.0])
        w = np.array([0.0, 0.0, 1.0])
    if plane.startswith("diagonal"):
        # Sutton's diagonal planes are up-forward, down-forward, up-back and down-back: an
        # "away" arrow goes forward whether it points up or down the page, "towards" back
        lean = math.radians(tilt if tilt else (45.0 if "away" in plane else -45.0))
        v = math.cos(lean) * v + math.sin(lean) * np.array([0.0, 0.0, 1.0])
        v /= np.linalg.norm(v)
        w = np.cross(u, v)
    elif plane in ("hits_wall", "hits_chest"):
        u = np.array([0.0, 0.0, 1.0 if plane == "hits_wall" else -1.0])
        w = np.cross(u, v)
    elif plane in ("hits_ceiling", "hits_floor"):
        u = np.array([0.0, 1.0 if plane == "hits_ceiling" else -1.0, 0.0])
        w = np.cross(u, v)
    if mirrored:
        u = -u
    return u, v, w


def stroke_of(movement: Movement, key: str) -> Stroke:
    """The stroke of a path arrow or finger-movement symbol (its ``key``)."""
    return _stroke(key, movement.alternating)


@functools.lru_cache(maxsize=4096)
def _stroke(key: str, alternating: bool) -> Stroke:
    """:func:`stroke_of` by what it depends on (a symbol key's base, fill and rotation; the
    movement's alternation): a dictionary has a few hundred distinct arrows."""
    template = load_movements()[key[:4]]
    fill, rotation = key[4], key[5]
    repetition = max(1, template.count(fill) if hasattr(template, "count") else 1)
    if isinstance(template, FingerMovement):
        curl = FINGER_CURL_DEGREES.get(template.motion, 30.0)
        profile = [curl * math.sin(math.pi * i / 4) for i in range(5)]
        if curl < 0:  # starts bent and opens: bent -> open
            profile = [-curl * (1 - i / 4) for i in range(5)]
        return Stroke(path=((0.0, 0.0, 0.0),) * 5, fingers=tuple(profile), repetition=repetition,
                      closed=True, kind="finger")
    assert isinstance(template, MovementTemplate)
    direction = template.rotations.direction(rotation) or standard_direction(rotation)
    u, v, w = arrow_frame(template.plane, direction.angle, direction.mirrored, template.tilt)
    shape = template.shape
    turns = bool(shape.orientation) and shape.orientation[0].kind in ("twist", "shake")
    # a fill drawn "reverse" goes the other way: a turn the other way round, else the path
    # from its end to its start (an arm circle's arrowhead on the other side)
    reverse = template.fills[fill].has("reverse")
    if shape.moves:
        points = np.array(shape.path(PATH_SAMPLES), dtype=float)
        if reverse and not turns:
            points = points[::-1]
        points -= points[0]
        metres = template.length * (points[:, :1] * u + points[:, 1:2] * v + points[:, 2:] * w)
    else:
        metres = np.zeros((PATH_SAMPLES + 1, 3))
    # a mirrored glyph turns the other way round (and so does a reversed turn)
    sense = -1.0 if direction.mirrored != (reverse and turns) else 1.0
    axis, turn = _turn(shape.orientation, u, v, w, _turn_samples(shape.orientation,
                                                                 len(metres)), sense)
    toward = bool(shape.orientation) and shape.orientation[0].kind == "flex"
    closed = shape.moves and float(np.linalg.norm(metres[-1])) < 0.25 * template.length
    return Stroke(path=tuple(map(tuple, np.round(metres, 6).tolist())), turn_axis=axis,
                  turn=turn, turn_toward=toward, repetition=repetition,
                  closed=bool(closed or not shape.moves), alternating=alternating,
                  kind=template.path)


def _turn_samples(primitives, samples: int) -> int:
    """Samples of a turn profile: the path's, or for a turn back and forth (a shake, a twist
    of several cycles) the next count that puts a sample on each of its extremes, so that
    sampling does not shave them off."""
    if not primitives or primitives[0].kind == "flex":
        return samples
    p = primitives[0]
    cycles = p.params.get("cycles", 1.0)
    per = 4 * cycles if p.kind == "shake" else cycles
    if per != int(per) or per <= 1:
        return samples
    steps = int(per) * math.ceil((samples - 1) / per)
    return steps + 1


def _turn(primitives, u, v, w, samples: int, sense: float = 1.0
          ) -> tuple[tuple[float, float, float], tuple[float, ...]]:
    """The hand's extra rotation (axis and degrees per sample) of a shape's twist, shake and
    flex primitives (the first one; shapes have at most one).  ``sense`` -1 turns a twist or
    shake the other way round: the mirror image of a turn about an axis is the opposite turn
    about the mirrored axis (a flex bends toward +v whichever way it is drawn)."""
    if not primitives:
        return (0.0, 0.0, 0.0), ()
    p = primitives[0]
    s = np.linspace(0.0, 1.0, samples)
    deg = p.params.get("deg", 90.0)
    cycles = p.params.get("cycles", 1.0)
    axes = {0.0: v, 1.0: w, 2.0: u}
    if p.kind == "twist":
        axis = axes[p.params.get("axis", 0.0)]
        angles = sense * (deg * (1 - np.cos(np.pi * cycles * s)) / 2 if cycles > 1
                          else deg * s)
    elif p.kind == "shake":
        axis = axes[p.params.get("axis", 0.0)]
        angles = sense * deg / 2 * np.sin(2 * np.pi * cycles * s)  # deg: the whole swing
    else:  # flex: the fingers bend toward +v (the solver finds the axis from the hand)
        axis = v
        angles = deg * np.sin(np.pi * s)
    return tuple(float(x) for x in axis), tuple(np.round(angles, 4).tolist())
