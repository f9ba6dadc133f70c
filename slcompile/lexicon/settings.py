"""The settings of the reading rules (``lexicon/reading-settings.tsv``): the choices SignWriting
leaves open, as one frozen object."""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

from slcompile.resources import data_file, read_tsv


@dataclass(frozen=True, slots=True)
class ReadingSettings:
    near_site_units: float = 9.0
    in_front_m: float = 0.07
    shoulders_page_y: float = 36.0
    contact_far_units: float = 45.0
    contact_between_units: float = 12.0
    neutral_contact_site: str = "chest"
    reach_m: float = 0.68
    far_from_body_units: float = 60.0
    side_view_palm: str = "midline"
    clear_of_head_m: float = 0.08
    neutral_lowest_site: str = "stomach"


@functools.cache
def load_reading_settings() -> ReadingSettings:
    """The packaged settings; every field must be given, with a value of its type."""
    path = data_file("lexicon", "reading-settings.tsv")
    fields = {f.name: f for f in dataclasses.fields(ReadingSettings)}
    values: dict[str, object] = {}
    for row in read_tsv("lexicon", "reading-settings.tsv"):
        if len(row) != 3 or row[0] not in fields:
            raise ValueError(f"{path}: unknown or malformed setting {row[:1]}")
        kind = type(fields[row[0]].default)
        try:
            values[row[0]] = kind(row[1])
        except ValueError:
            raise ValueError(f"{path}: setting {row[0]} needs a {kind.__name__}, got {row[1]!r}")
    if set(values) != set(fields):
        raise ValueError(f"{path}: settings missing: {sorted(set(fields) - set(values))}")
    if values["side_view_palm"] not in ("midline", "outward"):
        raise ValueError(f"{path}: side_view_palm is midline or outward")
    return ReadingSettings(**values)
