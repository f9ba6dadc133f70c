"""Body sites (``lexicon/sites.tsv``): named points fixed to joints, and where SignWriting draws
each one relative to the head circle, for reading written hand positions."""

from __future__ import annotations

import functools
from types import MappingProxyType
from typing import Mapping, NamedTuple

from slcompile.body.skeleton import load_skeleton
from slcompile.resources import data_file, read_tsv

METRES_PER_UNIT = 0.0064
"""FSW units to metres: a 36-unit head circle spans the ~0.23 m head (signwriting-notes §4.6);
used to spread hands written apart in neutral space."""


class Site(NamedTuple):
    name: str
    joint: str
    offset: tuple[float, float, float]
    description: str
    page: tuple[float, float] | None
    """Where SignWriting draws it, in FSW units from the head centre (x to the page's right,
    y down); None for sites that are not read from the page (arms, hands, hips)."""
    position: tuple[float, float, float]
    """On the default body, in metres."""
    outward: tuple[float, float, float] | None = None
    """The direction out of the body at the site that a touch comes from (unit), when it is
    not along ``offset`` (:meth:`slcompile.solve.body.BodyModel.outward`)."""

    @property
    def on_page(self) -> bool:
        return self.page is not None


@functools.cache
def load_sites() -> Mapping[str, Site]:
    skeleton = load_skeleton()
    centres = {j.name: j.center for j in skeleton.joints}
    path = data_file("lexicon", "sites.tsv")
    sites: dict[str, Site] = {}
    for row in read_tsv("lexicon", "sites.tsv"):
        if len(row) != 9:
            raise ValueError(f"{path}: site row {row[:1]} needs 9 columns, has {len(row)}")
        name, joint, dx, dy, dz, description, page_x, page_y, outward = row
        if joint not in centres:
            raise ValueError(f"{path}: site {name!r} names the unknown joint {joint!r}")
        offset = (float(dx), float(dy), float(dz))
        position = tuple(c + o for c, o in zip(centres[joint], offset))
        page = None if page_x == "-" else (float(page_x), float(page_y))
        sites[name] = Site(name, joint, offset, description, page, position,
                           _unit_vector(outward, path, name))
    return MappingProxyType(sites)


def _unit_vector(text: str, path, name: str) -> tuple[float, float, float] | None:
    """An ``outward`` cell: "-" (None) or "x,y,z", normalised."""
    if text == "-":
        return None
    values = tuple(float(v) for v in text.split(","))
    norm = sum(v * v for v in values) ** 0.5
    if len(values) != 3 or norm < 1e-9:
        raise ValueError(f"{path}: site {name!r} has no direction as outward: {text!r}")
    return tuple(round(v / norm, 6) for v in values)
