"""Drawing one posed avatar into one cell of a contact sheet, on the CPU, with matplotlib.

Owns the look: the mesh's parts coloured so that a sign reads at a glance (skin on the hands
and face against a long-sleeved shirt, lips, brows, trousers: :func:`part_colours`; iris and
pupil discs turned with the eyeball joints, the mesh's eyeballs being plain white:
:func:`eye_discs`), the two views (``front``: seen by the addressee; ``side``: from the
signer's right), the framing (:func:`frame_row`: one square window per sign and view, around
the head and the hands that sign, so that fingers and face are large; one scale for both
views) and
:func:`draw_cell`, which projects the triangles orthographically, drops those facing away,
shades each by two lights and paints them back to front with Agg (a 2D ``PolyCollection``:
matplotlib's 3D axes would sort the same triangles more slowly and without control over the
framing).  The result is an RGB array; the same input gives the same pixels.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from slcompile.avatars import Avatar

VIEWS = ("front", "side")
BACKGROUND = (1.0, 1.0, 1.0)
SKIN = (0.88, 0.70, 0.57)
SHIRT = (0.30, 0.42, 0.62)
TROUSERS = (0.25, 0.25, 0.30)
EYE_WHITE = (0.97, 0.97, 0.95)
IRIS = (0.18, 0.12, 0.08)
LIPS = (0.76, 0.47, 0.44)
BROWS = (0.30, 0.20, 0.14)
TONGUE = (0.75, 0.30, 0.32)
PUPIL = (0.02, 0.02, 0.02)
IRIS_RADIUS_M, PUPIL_RADIUS_M = 0.0065, 0.0028
DISC_SIDES = 12
SHIRT_JOINTS = ("vl5", "vl3", "vl1", "vt10", "vt6", "vt1", "sternoclavicular",
                "acromioclavicular", "shoulder", "elbow")
TROUSER_JOINTS = ("HumanoidRoot", "sacroiliac", "hip", "knee", "ankle", "subtalar",
                  "midtarsal", "metatarsal")
LIGHTS = ((np.array([-0.35, 0.55, 1.0]), 0.75), (np.array([0.6, 0.2, 0.4]), 0.25))
AMBIENT = 0.28


class Frame(NamedTuple):
    """A square window on the body in the view's plane: its centre (metres, horizontal and
    vertical in the view) and half its side."""

    centre_x: float
    centre_y: float
    half_size: float


def _joint_part(name: str) -> str:
    bare = name[2:] if name[:2] in ("l_", "r_") else name
    if bare in SHIRT_JOINTS:
        return "shirt"
    if bare in TROUSER_JOINTS:
        return "trousers"
    if bare.startswith("lip"):
        return "lips"
    if bare.startswith("brow"):
        return "brows"
    if bare.startswith("tongue"):
        return "tongue"
    return "skin"


@functools.cache
def part_colours(avatar: Avatar) -> np.ndarray:
    """Each vertex's base colour (V, 3): clothes where the joint that moves it most is clothed
    (a crisp collar and cuffs), else the colours of the face parts its joints belong to,
    blended by its skinning weights (so that lips and brows fade into the skin)."""
    mesh = avatar.mesh
    by_part = {"skin": SKIN, "shirt": SHIRT, "trousers": TROUSERS, "lips": LIPS,
               "brows": BROWS, "tongue": TONGUE, "eyes": EYE_WHITE}
    parts = ["eyes" if name.endswith("_eyeball_joint") else _joint_part(name)
             for name in avatar.skeleton.names]
    clothed = np.array([part in ("shirt", "trousers") for part in parts])
    uncovered = np.array([by_part["skin" if part in ("shirt", "trousers") else part]
                          for part in parts])
    weights = mesh.weights / mesh.weights.sum(axis=1, keepdims=True)
    colours = np.einsum("vk,vkc->vc", weights, uncovered[mesh.joints])
    main = mesh.joints[np.arange(len(mesh.joints)), np.argmax(mesh.weights, axis=1)]
    dressed = clothed[main]
    colours[dressed] = np.array([by_part[parts[j]] for j in main[dressed]])
    return colours


def eye_discs(avatar: Avatar, rotations: np.ndarray, positions: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Iris and pupil discs on the front of both eyeballs (the mesh's eyeballs are plain
    white), for one pose given by every joint's world rotation (J, 3, 3) and position (J, 3):
    vertices, triangles (indices into those vertices) and per-vertex colours."""
    names = avatar.skeleton.names
    angles = np.linspace(0, 2 * np.pi, DISC_SIDES, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
    vertices, triangles, colours = [], [], []
    radius = _eyeball_radius(avatar)
    for side in "lr":
        j = names.index(f"{side}_eyeball_joint")
        for disc_radius, lift, colour in ((IRIS_RADIUS_M, 0.0008, IRIS),
                                          (PUPIL_RADIUS_M, 0.0012, PUPIL)):
            local = np.vstack([[0.0, 0.0, 0.0], ring * disc_radius])
            depth = np.sqrt(max(radius ** 2 - disc_radius ** 2, 0.0))
            local[1:, 2] = depth
            local[0, 2] = radius
            local[:, 2] += lift
            start = sum(len(v) for v in vertices)
            vertices.append(local @ rotations[j].T + positions[j])
            fan = [(start, start + 1 + k, start + 1 + (k + 1) % DISC_SIDES)
                   for k in range(DISC_SIDES)]
            triangles.append(np.array(fan))
            colours.append(np.tile(colour, (DISC_SIDES + 1, 1)))
    return np.vstack(vertices), np.vstack(triangles), np.vstack(colours)


def _eyeball_radius(avatar: Avatar) -> float:
    names = avatar.skeleton.names
    mesh = avatar.mesh
    j = names.index("r_eyeball_joint")
    on_eye = mesh.joints[:, 0] == j
    centre = np.array(avatar.skeleton["r_eyeball_joint"].center)
    return float(np.linalg.norm(mesh.positions[on_eye] - centre, axis=1).max())


def project(vertices: np.ndarray, view: str) -> np.ndarray:
    """View coordinates (V, 3): horizontal, vertical, toward the camera.  The front camera looks
    at the signer's face (the signer's left on the viewer's right); the side camera stands at
    the signer's right, the signer facing the viewer's right."""
    x, y, z = vertices[..., 0], vertices[..., 1], vertices[..., 2]
    if view == "front":
        return np.stack([x, y, z], axis=-1)
    if view == "side":
        return np.stack([z, y, -x], axis=-1)
    raise ValueError(f"view must be one of {VIEWS}, not {view!r}")


def shaded_triangles(vertices: np.ndarray, triangles: np.ndarray, colours: np.ndarray,
                     view: str, frame: Frame) -> tuple[np.ndarray, np.ndarray]:
    """The triangles that face the camera and touch the frame, back to front: their 2D corners
    (F, 3, 2) in frame units (-1..1) and their shaded colours (F, 3)."""
    points = project(vertices, view)
    corners = points[triangles]
    normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    length = np.linalg.norm(normal, axis=1)
    flat = (corners[:, :, :2] - [frame.centre_x, frame.centre_y]) / frame.half_size
    inside = (flat.max(axis=1) > -1).all(axis=1) & (flat.min(axis=1) < 1).all(axis=1)
    keep = (length > 0) & (normal[:, 2] > 0) & inside
    normal = normal[keep] / length[keep, None]
    shade = np.full(len(normal), AMBIENT)
    for direction, strength in LIGHTS:
        shade += strength * np.clip(normal @ (direction / np.linalg.norm(direction)), 0, 1)
    base = colours[triangles[keep]].mean(axis=1)
    order = np.argsort(corners[keep][:, :, 2].mean(axis=1), kind="stable")  # far first
    return flat[keep][order], np.clip(base[order] * shade[order, None], 0, 1)


class Canvas:
    """One reusable matplotlib figure the size of a cell (Agg, no display)."""

    def __init__(self, pixels: int):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.pixels = pixels
        self.figure = Figure(figsize=(pixels / 100, pixels / 100), dpi=100,
                             facecolor=BACKGROUND)
        self.canvas = FigureCanvasAgg(self.figure)
        self.axes = self.figure.add_axes((0, 0, 1, 1))
        self.axes.set_axis_off()
        self.axes.set_xlim(-1, 1)
        self.axes.set_ylim(-1, 1)
        self.drawn = None

    def draw(self, polygons: np.ndarray, colours: np.ndarray) -> np.ndarray:
        """The polygons (in -1..1 both ways, +y up) painted in order on the background: an
        RGB array (pixels, pixels, 3) of uint8.  Edges in the face colour close the hairline
        seams that antialiasing leaves between neighbouring triangles."""
        from matplotlib.collections import PolyCollection

        if self.drawn is not None:
            self.drawn.remove()
        self.drawn = PolyCollection(polygons, facecolors=colours, edgecolors=colours,
                                    linewidths=0.5, antialiased=True)
        self.axes.add_collection(self.drawn, autolim=False)
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[:, :, :3].copy()


def draw_cell(canvas: Canvas, avatar: Avatar, vertices: np.ndarray, rotations: np.ndarray,
              positions: np.ndarray, view: str, frame: Frame) -> np.ndarray:
    """One pose drawn in ``view`` through ``frame``: RGB uint8.  ``vertices`` (V, 3) is the
    skinned mesh, ``rotations`` (J, 3, 3) and ``positions`` (J, 3) the joints (for the eyes)."""
    disc_vertices, disc_triangles, disc_colours = eye_discs(avatar, rotations, positions)
    triangles = np.vstack([avatar.mesh.indices.reshape(-1, 3), disc_triangles + len(vertices)])
    polygons, shaded = shaded_triangles(
        np.vstack([vertices, disc_vertices]), triangles,
        np.vstack([part_colours(avatar), disc_colours]), view, frame)
    return canvas.draw(polygons, shaded)


FRAME_MARGIN = 1.12
MIN_HALF_SIZE_M = 0.24
"""The smallest window (half its side): the head and shoulders."""
HAND_MOVED_M = 0.10
"""A hand is in the sign (and framed) where it is this far from where it hangs at rest."""


@functools.cache
def part_masks(avatar: Avatar) -> dict[str, np.ndarray]:
    """Which vertices are the head (face, jaw, skull) and each hand (wrist and fingers), by the
    joint that moves them most."""
    skeleton = avatar.skeleton
    mesh = avatar.mesh
    main = mesh.joints[np.arange(len(mesh.joints)), np.argmax(mesh.weights, axis=1)]
    head = [i for i, j in enumerate(skeleton) if j.group in ("face", "tongue")
            or j.name == "skullbase"]
    masks = {"head": np.isin(main, head)}
    for side in "lr":
        hand = [i for i, j in enumerate(skeleton) if j.name.startswith(f"{side}_")
                and (j.group == "hand" or j.name == f"{side}_wrist")]
        masks[side] = np.isin(main, hand)
    return masks


def frame_row(avatar: Avatar, posed: np.ndarray, views: tuple[str, ...]) -> dict[str, Frame]:
    """One window per view for a row of poses ``posed`` (T, V, 3): square, around the head and
    the hands that take part in the sign at any of them, the same size in every view (so front
    and side show the body at one scale)."""
    masks = part_masks(avatar)
    rest = avatar.mesh.positions
    parts = [posed[:, masks["head"]].reshape(-1, 3)]
    for side in "lr":
        hand = posed[:, masks[side]]
        moved = np.linalg.norm(hand.mean(axis=1) - rest[masks[side]].mean(axis=0), axis=1)
        parts.append(hand[moved > HAND_MOVED_M].reshape(-1, 3))
    chosen = np.vstack(parts)
    boxes = {}
    for view in views:
        points = project(chosen, view)
        boxes[view] = (points[:, :2].min(axis=0), points[:, :2].max(axis=0))
    half = max(MIN_HALF_SIZE_M, FRAME_MARGIN * max(
        float((high - low).max()) / 2 for low, high in boxes.values()))
    frames = {}
    for view, (low, high) in boxes.items():
        centre = (low + high) / 2
        # a window larger than the box hangs from just above the head: more body below
        centre_y = min(float(centre[1]), float(high[1]) + 0.03 - half)
        frames[view] = Frame(float(centre[0]), centre_y, half)
    return frames
