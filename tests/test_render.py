"""Contact sheets (``slcompile render``): the layout of a three-sign sheet, cells that show
something, poses that are not the rest pose, identical bytes, and the command's bad input."""

from __future__ import annotations

import io

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from slcompile.avatars import load_avatar
from slcompile.cli import main
from slcompile.compiler import compile_to_gltf
from slcompile.conformance.gltfread import read_gltf_file
from slcompile.pipeline import CompileOptions
from slcompile.render import SheetOptions, layout, png_bytes, render_sheets
from slcompile.render.draw import BACKGROUND, Canvas, draw_cell, frame_row
from slcompile.render.poses import joint_transforms, key_times, skinned_vertices
from slcompile.syntax import parse

CELL = 128
THREE = ("HELLO", "THANK-YOU", "FATHER")
HELLO = "AS14c20S27106M518x529S14c20481x471S27106503x489"
PAPER = (255, 255, 255)


def _document(signs: list[dict]):
    """The signs as one FSW document, each entry glossed by its label."""
    document = parse("\n".join(sign["fsw"] for sign in signs), name="common", fmt="fsw")
    entries = tuple(entry._replace(glosses=(sign["label"],), id=sign["id"])
                    for entry, sign in zip(document.entries, signs))
    return document._replace(entries=entries)


@pytest.fixture(scope="module")
def three(common_signs):
    signs = [next(s for s in common_signs if s["label"] == label) for label in THREE]
    return _document(signs)


@pytest.fixture(scope="module")
def sheet(three):
    return render_sheets([three], load_avatar("man"), SheetOptions(cell=CELL))


def _size(frames: int, views: tuple[str, ...], cell: int) -> tuple[int, int]:
    page = layout(1, frames, views, cell)
    return page.width, page.height


def _crop(image, box) -> np.ndarray:
    return np.asarray(image.crop(box).convert("RGB")).astype(int)


def test_three_signs_one_row_each_every_cell_drawn(sheet):
    assert not sheet.failed and len(sheet.pages) == 1
    page = sheet.pages[0]
    assert [row.gloss for row in page.rows] == list(THREE)
    frames = len(page.rows[0].poses)
    assert frames == 2  # the ends of the hold and of the movement (FATHER: padded)
    assert all(len(row.poses) == frames for row in page.rows)
    expected = layout(3, frames, ("front", "side"), CELL)
    assert page.image.size == (expected.width, expected.height)
    assert len(page.layout.rows) == 3
    tops = [box[1] for box in page.layout.rows]
    assert tops == sorted(tops) and all(
        upper[3] < lower[1] for upper, lower in zip(page.layout.rows, page.layout.rows[1:]))
    kinds = [(c.row, c.kind, c.view) for c in page.layout.cells]
    for row in range(3):
        assert kinds.count((row, "signwriting", None)) == 1
        assert kinds.count((row, "pose", "front")) == frames
        assert kinds.count((row, "pose", "side")) == frames
    sizes = {(c.box[2] - c.box[0], c.box[3] - c.box[1]) for c in page.layout.cells}
    assert sizes == {(CELL, CELL)}
    for cell in page.layout.cells:
        pixels = _crop(page.image, cell.box)
        background = BACKGROUND_RGB if cell.kind == "pose" else PAPER
        drawn = (np.abs(pixels - background).max(axis=2) > 40).mean()
        assert drawn > 0.02, f"{cell} is (nearly) empty"
        row_box = page.layout.rows[cell.row]
        assert row_box[1] <= cell.box[1] and cell.box[3] <= row_box[3]


BACKGROUND_RGB = tuple(round(255 * c) for c in BACKGROUND)


def test_key_poses_are_not_the_rest_pose(three):
    """The sheet's pose cells are what draw_cell makes of the sampled poses, and those differ
    from the body at rest drawn through the same window."""
    avatar = load_avatar("man")
    gltf = read_gltf_file(compile_to_gltf([three], avatar=avatar, mesh=False,
                                          options=CompileOptions(sentence=False)).gltf.glb())
    animation = gltf.animations[0]  # HELLO
    poses = key_times(animation.extras["segments"], animation.duration, 2)
    assert [p.kind for p in poses] == ["hold", "move"] and all(p.ended for p in poses)
    rotations, positions = joint_transforms(gltf, animation, avatar.skeleton.names,
                                            [p.time_s for p in poses])
    posed = skinned_vertices(avatar, rotations, positions)
    frames = frame_row(avatar, posed, ("front", "side"))
    canvas = Canvas(CELL)
    rest_rotations = np.repeat(np.eye(3)[None], len(avatar.skeleton), axis=0)
    rest_positions = np.array([joint.center for joint in avatar.skeleton])
    for view in ("front", "side"):
        rest = draw_cell(canvas, avatar, avatar.mesh.positions, rest_rotations, rest_positions,
                         view, frames[view])
        for k in range(len(poses)):
            drawn = draw_cell(canvas, avatar, posed[k], rotations[:, k], positions[:, k], view,
                              frames[view])
            changed = (np.abs(drawn.astype(int) - rest).max(axis=2) > 40).mean()
            assert changed > 0.05, f"{view} pose {k} looks like the rest pose"


def test_sheet_cells_are_the_drawn_poses(sheet, three):
    avatar = load_avatar("man")
    page = sheet.pages[0]
    gltf = read_gltf_file(compile_to_gltf([three], avatar=avatar, mesh=False,
                                          options=CompileOptions(sentence=False)).gltf.glb())
    animation = gltf.animations[1]  # THANK-YOU
    row = page.rows[1]
    rotations, positions = joint_transforms(gltf, animation, avatar.skeleton.names,
                                            [p.time_s for p in row.poses])
    posed = skinned_vertices(avatar, rotations, positions)
    frames = frame_row(avatar, posed, ("front", "side"))
    cell = next(c for c in page.layout.cells if c.row == 1 and c.column == 1 and c.view == "side")
    drawn = draw_cell(Canvas(CELL), avatar, posed[1], rotations[:, 1], positions[:, 1], "side",
                      frames["side"])
    assert np.array_equal(_crop(page.image, cell.box), drawn.astype(int))


def test_same_input_same_bytes():
    document = parse(HELLO, name="hello", fmt="fsw")
    options = SheetOptions(cell=96, views=("front",), frames=1)
    first, second = (png_bytes(render_sheets([document], load_avatar("man"), options)
                               .pages[0].image) for _ in range(2))
    assert first == second
    image = Image.open(io.BytesIO(first))
    assert image.size == _size(1, ("front",), 96)
    assert not {"Software", "Creation Time", "date:create"} & set(image.info)


# --- the command line ------------------------------------------------------------------------

def _run(*args):
    return CliRunner().invoke(main, ["render", *args], catch_exceptions=False)


def test_command_writes_a_sheet_and_pages(tmp_path):
    out = tmp_path / "sheet.png"
    result = _run("--fsw", HELLO, "--view", "front", "--frames", "3", "--cell", "96",
                  "-o", str(out))
    assert result.exit_code == 0, result.output
    image = Image.open(out)
    assert image.size == _size(3, ("front",), 96)
    result = _run("--fsw", HELLO, "--fsw", HELLO, "--view", "side", "--frames", "1", "--cell",
                  "96", "--rows-per-page", "1", "-o", str(out))
    assert result.exit_code == 0, result.output
    assert (tmp_path / "sheet-1.png").exists() and (tmp_path / "sheet-2.png").exists()


def test_command_bad_input(tmp_path):
    out = tmp_path / "sheet.png"
    bad = tmp_path / "bad.fsw"
    bad.write_text("M518x529S14c20481x471S27106503x889\n" + HELLO + "\n")
    result = _run(str(bad), "--view", "front", "--frames", "1", "--cell", "96", "-o", str(out))
    assert result.exit_code == 1
    assert "SW102" in result.stderr and "Traceback" not in result.output
    assert Image.open(out).size == _size(1, ("front",), 96)

    nothing = tmp_path / "nothing.fsw"
    nothing.write_text("M518x529S38800464x496\n")  # punctuation only: no sign to draw
    result = _run(str(nothing), "-o", str(tmp_path / "none.png"))
    assert result.exit_code == 1 and "nothing to draw" in result.stderr
    assert not (tmp_path / "none.png").exists()

    assert _run(str(tmp_path / "missing.fsw"), "-o", str(out)).exit_code == 1
    result = _run("--fsw", HELLO, "--avatar", "nobody", "-o", str(out))
    assert result.exit_code == 1 and "SW403" in result.stderr
    assert _run("--fsw", HELLO, "-o", str(tmp_path / "sheet.jpg")).exit_code == 2
    assert _run("--fsw", HELLO, "--frames", "0", "-o", str(out)).exit_code == 2
    assert _run("--fsw", HELLO, "--view", "top", "-o", str(out)).exit_code == 2
    assert _run("-o", str(out)).exit_code == 2


def test_key_times_thin_and_pad():
    segments = [{"t0": 0.0, "t1": 0.5, "kind": "transition", "symbols": []},
                {"t0": 0.5, "t1": 0.7, "kind": "hold", "symbols": [0]},
                {"t0": 0.7, "t1": 1.5, "kind": "move", "symbols": [1]},
                {"t0": 1.5, "t1": 1.7, "kind": "hold", "symbols": [2]},
                {"t0": 1.7, "t1": 2.2, "kind": "transition", "symbols": []}]
    assert [p.time_s for p in key_times(segments, 2.2, 3)] == [0.7, 1.5, 1.7]
    assert [p.time_s for p in key_times(segments, 2.2, 2)] == [0.7, 1.7]
    padded = key_times(segments, 2.2, 4)
    assert [(p.time_s, p.kind, p.ended) for p in padded] == [
        (0.7, "hold", True), (1.1, "move", False), (1.5, "move", True), (1.7, "hold", True)]
    unmarked = [dict(s, symbols=[]) for s in segments]  # a keyframe-lexicon sign
    assert [p.time_s for p in key_times(unmarked, 2.2, 3)] == [0.7, 1.5, 1.7]


def test_tall_rows_split_into_pages(monkeypatch):
    """No page passes MAX_PAGE_HEIGHT, whatever rows_per_page says (lowered here so that
    small cells show it: two rows fit)."""
    from slcompile.render import sheet

    two_rows = layout(2, 1, ("front",), 96).height
    monkeypatch.setattr(sheet, "MAX_PAGE_HEIGHT", two_rows + 5)
    text = "\n".join([HELLO] * 3)
    rendered = render_sheets([parse(text, name="hellos", fmt="fsw")], load_avatar("man"),
                             SheetOptions(cell=96, frames=1, views=("front",)))
    assert [len(page.rows) for page in rendered.pages] == [2, 1]
    assert all(page.image.size[1] <= two_rows + 5 for page in rendered.pages)
