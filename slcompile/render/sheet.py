"""Contact sheets: every sign of the input in one row, its SignWriting beside its key poses.

Owns the layout (:func:`layout`: one row per sign; a SignWriting cell, then N pose columns,
each holding the front view, the side view or both stacked, every cell the same square size,
a label strip under the poses), the labels (gloss; under each pose its time and the symbols
of the segment it ends, by ISWA key and name) and :func:`render_sheets`: compile, read the
file back (:mod:`slcompile.conformance.gltfread`), sample the key poses
(:mod:`slcompile.render.poses`), draw them (:mod:`slcompile.render.draw`) and paste everything
into pages of at most ``rows_per_page`` rows.  :func:`png_bytes` writes a page without
timestamps or other metadata, so the same input gives the same bytes.
"""

from __future__ import annotations

import dataclasses
import functools
import io
from dataclasses import dataclass
from typing import NamedTuple, Sequence

from slcompile.avatars import Avatar
from slcompile.compiler import compile_to_gltf
from slcompile.conformance.gltfread import Animation, read_gltf_file
from slcompile.errors import Diagnostic
from slcompile.ir.sign import Document, Sign
from slcompile.ir.symbols import iswa2010
from slcompile.pipeline import CompileOptions
from slcompile.render.draw import VIEWS, Canvas, draw_cell, frame_row
from slcompile.render.poses import (DEFAULT_FRAME_CAP, KeyPose, joint_transforms, key_times,
                                    segment_boundaries, skinned_vertices)
from slcompile.syntax import parse

MARGIN, GAP, ROW_GAP = 10, 6, 14
LINE = 15
LABEL_LINES = 2
LABEL = LABEL_LINES * LINE + 6
PAPER = (255, 255, 255)
CELL_EDGE = (205, 208, 214)
INK, FAINT = (20, 20, 24), (95, 98, 108)
SIGNWRITING_SCALE = 2.5
"""The visualizer draws one pixel per FSW unit; a sheet draws it this much larger at most."""
MAX_FRAMES = 12
MAX_ROWS_PER_PAGE = 40
MAX_PAGE_HEIGHT = 30_000
"""Pixels; pages are split sooner where rows are tall (big cells), which keeps every page
openable by common viewers and its memory bounded."""


@dataclass(frozen=True)
class SheetOptions:
    """What a sheet may vary: poses per sign (None: the segment boundaries, at most
    :data:`~slcompile.render.poses.DEFAULT_FRAME_CAP`), the views, the cell size in pixels and
    the rows of one page."""

    frames: int | None = None
    views: tuple[str, ...] = VIEWS
    cell: int = 256
    rows_per_page: int = MAX_ROWS_PER_PAGE

    def __post_init__(self) -> None:
        if self.frames is not None and not 1 <= self.frames <= MAX_FRAMES:
            raise ValueError(f"frames must be 1 to {MAX_FRAMES}")
        if not self.views or any(view not in VIEWS for view in self.views):
            raise ValueError(f"views must be some of {VIEWS}")
        if not 96 <= self.cell <= 1024:
            raise ValueError("a cell must be 96 to 1024 pixels")
        if not 1 <= self.rows_per_page <= MAX_ROWS_PER_PAGE:
            raise ValueError(f"a page holds 1 to {MAX_ROWS_PER_PAGE} rows")


class Cell(NamedTuple):
    """A cell of a page: ``kind`` "signwriting" or "pose", its row, its pose column (from 0;
    None for the SignWriting cell), its view, and its box (left, top, right, bottom) in
    pixels."""

    kind: str
    row: int
    column: int | None
    view: str | None
    box: tuple[int, int, int, int]


class Layout(NamedTuple):
    """Where everything of a page goes: its size, each row's box and every cell."""

    width: int
    height: int
    rows: tuple[tuple[int, int, int, int], ...]
    cells: tuple[Cell, ...]


class Row(NamedTuple):
    """One sign of a sheet: its clip name, gloss, FSW, spatial symbol keys, key poses, and
    whether its motion is the keyframe lexicon's (its segments then name no symbols)."""

    name: str
    gloss: str | None
    source: str
    symbols: tuple[str, ...]
    poses: tuple[KeyPose, ...]
    keyframes: bool = False


class Page(NamedTuple):
    """One PNG of a sheet: the picture (a PIL RGB image), its layout and its rows."""

    image: object
    layout: Layout
    rows: tuple[Row, ...]


class Rendered(NamedTuple):
    """The pages of a sheet, the diagnostics by document and the signs not drawn."""

    pages: tuple[Page, ...]
    per_document: tuple[tuple[Diagnostic, ...], ...]
    failed: tuple[str, ...]


def layout(rows: int, frames: int, views: Sequence[str], cell: int) -> Layout:
    """The boxes of a page of ``rows`` signs with ``frames`` poses, each in ``views`` (stacked
    in that order), cells of ``cell`` pixels."""
    row_height = len(views) * cell + (len(views) - 1) * GAP + LABEL
    width = 2 * MARGIN + (frames + 1) * cell + frames * GAP
    height = 2 * MARGIN + rows * row_height + (rows - 1) * ROW_GAP
    row_boxes, cells = [], []
    for row in range(rows):
        top = MARGIN + row * (row_height + ROW_GAP)
        row_boxes.append((MARGIN, top, width - MARGIN, top + row_height))
        cells.append(Cell("signwriting", row, None, None, (MARGIN, top, MARGIN + cell,
                                                             top + cell)))
        for column in range(frames):
            left = MARGIN + (column + 1) * (cell + GAP)
            for v, view in enumerate(views):
                y = top + v * (cell + GAP)
                cells.append(Cell("pose", row, column, view, (left, y, left + cell, y + cell)))
    return Layout(width, height, tuple(row_boxes), tuple(cells))


def render_sheets(documents: Sequence[Document], avatar: Avatar,
                  options: SheetOptions = SheetOptions(),
                  compile_options: CompileOptions = CompileOptions()) -> Rendered:
    """Compile the signs of ``documents`` on ``avatar`` and draw their contact sheet, one row
    per sign in input order, ``options.rows_per_page`` rows to a page (fewer where the page
    would be taller than :data:`MAX_PAGE_HEIGHT`; no pages when no sign could be compiled)."""
    compiled = compile_to_gltf(documents, avatar=avatar, mesh=False,  # the poses only
                               options=dataclasses.replace(compile_options, sentence=False))
    gltf = read_gltf_file(compiled.gltf.glb())
    animations = gltf.animations
    frames = options.frames or max(
        [1] + [min(DEFAULT_FRAME_CAP, len(segment_boundaries(a.extras["segments"])))
               for a in animations])
    rows = [_row(animation, frames) for animation in animations]
    canvas = Canvas(options.cell)
    row_pitch = layout(1, frames, options.views, options.cell).height - 2 * MARGIN + ROW_GAP
    fit = (MAX_PAGE_HEIGHT - 2 * MARGIN + ROW_GAP) // row_pitch
    per_page = max(1, min(options.rows_per_page, fit))
    pages = []
    for start in range(0, len(rows), per_page):
        part = rows[start:start + per_page]
        page_layout = layout(len(part), frames, options.views, options.cell)
        pages.append(_draw_page(gltf, animations[start:start + len(part)], part, page_layout,
                                avatar, options, canvas))
    return Rendered(tuple(pages), compiled.per_document, compiled.failed)


def _row(animation: Animation, frames: int) -> Row:
    extras = animation.extras
    source = extras["source"]
    return Row(animation.name, extras.get("gloss"), source, _spatial_keys(source),
               tuple(key_times(extras["segments"], animation.duration, frames)),
               extras.get("origin") == "keyframes")


def _spatial_keys(fsw: str) -> tuple[str, ...]:
    document = parse(fsw, name="source", fmt="fsw")
    for entry in document.entries:
        for item in entry.items:
            if isinstance(item, Sign):
                return tuple(symbol.key for symbol in item.symbols)
    return ()


def _draw_page(gltf, animations, rows: list[Row], page: Layout, avatar: Avatar,
               options: SheetOptions, canvas: Canvas) -> Page:
    from PIL import Image, ImageDraw

    sheet = Image.new("RGB", (page.width, page.height), PAPER)
    pen = ImageDraw.Draw(sheet)
    names = avatar.skeleton.names
    for r, (animation, row) in enumerate(zip(animations, rows)):
        rotations, positions = joint_transforms(gltf, animation, names,
                                                [pose.time_s for pose in row.poses])
        posed = skinned_vertices(avatar, rotations, positions)
        frames = frame_row(avatar, posed, options.views)
        cells = [c for c in page.cells if c.row == r]
        _draw_signwriting(sheet, pen, row, cells[0].box, page.rows[r])
        for k, pose in enumerate(row.poses):
            stack = [c for c in cells if c.column == k]
            for cell in stack:
                pixels = draw_cell(canvas, avatar, posed[k], rotations[:, k], positions[:, k],
                                   cell.view, frames[cell.view])
                sheet.paste(Image.fromarray(pixels), cell.box[:2])
                pen.rectangle(_outline(cell.box), outline=CELL_EDGE)
            _draw_pose_label(pen, pose, row, stack[-1].box, options.cell)
        if r + 1 < len(rows):
            y = page.rows[r][3] + ROW_GAP // 2
            pen.line([(MARGIN, y), (page.width - MARGIN, y)], fill=CELL_EDGE)
    return Page(sheet, page, tuple(rows))


def _outline(box: tuple[int, int, int, int]) -> tuple[int, int, int, int]:
    left, top, right, bottom = box
    return (left - 1, top - 1, right, bottom)


def _draw_signwriting(sheet, pen, row: Row, box, row_box) -> None:
    """The gloss over the sign's SignWriting in the first cell; under it, the legend of the
    sign's symbols (index, key, name) as far as the row has room."""
    from PIL import Image
    from signwriting.visualizer.visualize import signwriting_to_image

    left, top, right, bottom = box
    pen.rectangle(_outline(box), outline=CELL_EDGE)
    title = row.gloss or row.name
    pen.text((left + 8, top + 6), _fit(pen, title, right - left - 16, _font(16, True)),
             fill=INK, font=_font(16, True))
    image = signwriting_to_image(row.source).convert("RGBA")
    room_w, room_h = right - left - 24, bottom - top - 40
    scale = min(SIGNWRITING_SCALE, room_w / image.width, room_h / image.height)
    size = (max(1, round(image.width * scale)), max(1, round(image.height * scale)))
    image = image.resize(size, Image.Resampling.LANCZOS)
    x = left + (right - left - size[0]) // 2
    y = top + 32 + (bottom - top - 32 - size[1]) // 2
    sheet.paste(image, (x, y), image)
    font = _font(11)
    y = bottom + 6
    for index, key in enumerate(row.symbols):
        if y + LINE > row_box[3]:
            break
        text = f"{index}  {key}  {_symbol_name(key)}"
        pen.text((left, y), _fit(pen, text, right - left, font), fill=FAINT, font=font)
        y += LINE - 2


def _draw_pose_label(pen, pose: KeyPose, row: Row, box, width: int) -> None:
    """Under a pose column: its time and what it shows (the end of a hold or movement, or a
    point within one), then the symbols of that segment by key and name."""
    left, _, _, bottom = box
    where = f"end of {pose.kind}" if pose.ended else f"during {pose.kind}"
    pen.text((left + 2, bottom + 4), f"{pose.time_s:.2f} s  {where}", fill=INK,
             font=_font(12, True))
    keys = [row.symbols[i] for i in pose.symbols if i < len(row.symbols)]
    if len(keys) == 1:
        text = f"{keys[0]} {_symbol_name(keys[0])}"
    else:
        text = "  ".join(keys) or ("(keyframe lexicon)" if row.keyframes else "(no symbol)")
    font = _font(12)
    pen.text((left + 2, bottom + 4 + LINE), _fit(pen, text, width - 4, font), fill=FAINT,
             font=font)


def _symbol_name(key: str) -> str:
    table = iswa2010()
    return table.base(key).iswa_name if table.is_valid(key) else ""


def _fit(pen, text: str, width: int, font) -> str:
    """``text``, cut with an ellipsis to fit ``width`` pixels."""
    if pen.textlength(text, font=font) <= width:
        return text
    while text and pen.textlength(text + "…", font=font) > width:
        text = text[:-1]
    return text.rstrip() + "…"


@functools.cache
def _font(size: int, bold: bool = False):
    """DejaVu Sans, which matplotlib ships (the same glyphs on every machine)."""
    from pathlib import Path

    import matplotlib
    from PIL import ImageFont

    name = "DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"
    return ImageFont.truetype(str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / name),
                              size)


def png_bytes(image, colours: int | None = None) -> bytes:
    """The page as PNG: no timestamps, no text chunks, the same bytes for the same pixels;
    with ``colours``, first reduced to a palette of that many (median cut, no dithering: a
    third of the size, for pictures kept in a repository)."""
    from PIL import Image

    if colours:
        image = image.quantize(colors=colours, method=Image.Quantize.MEDIANCUT,
                               dither=Image.Dither.NONE)
    out = io.BytesIO()
    image.save(out, format="PNG", optimize=True)
    return out.getvalue()
