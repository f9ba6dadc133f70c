"""``slcompile preview``: the page's contents (signs, readings, SignWriting, the embedded .glb),
its determinism and errors, and the page itself played in headless Chromium from file:// and
from a static server (tools/npm/preview_check.mjs, software WebGL by SwiftShader).

Missing chromium or tools/npm/node_modules fails the test: ``bash tools/test.sh`` installs them.
"""

from __future__ import annotations

import base64
import io
import json
import re
import shutil
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from slcompile.cli import main
from slcompile.preview.page import BACKGROUND
from slcompile.preview.signwriting import FILL_PLANE, LINE_PLANE, draw_sign

from gltf_tools import INSTALL_HINT, NPM, node

REPO = Path(__file__).resolve().parents[1]
SENTENCE = REPO / "examples" / "sentence.fsw"
PREVIEW_CHECK = NPM / "preview_check.mjs"
CHROMIUM = "/usr/bin/chromium"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def page(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("preview") / "page.html"
    result = run("preview", SENTENCE, "-o", path)
    assert result.exit_code == 0, result.output
    return path


def embedded(page: Path) -> tuple[dict, dict]:
    """The page's data and the glTF JSON of its embedded .glb."""
    text = page.read_text(encoding="utf-8")
    data = json.loads(re.search(r'<script type="application/json" id="slcompile-data">(.*?)'
                                r'</script>', text, re.S).group(1))
    glb = base64.b64decode(re.search(r'id="slcompile-glb">(.*?)</script>', text, re.S).group(1))
    magic, version, _ = struct.unpack_from("<4sII", glb)
    assert (magic, version) == (b"glTF", 2)
    length, kind = struct.unpack_from("<I4s", glb, 12)
    assert kind == b"JSON"
    return data, json.loads(glb[20:20 + length])


def test_page_is_self_contained(page):
    text = page.read_text(encoding="utf-8")
    outside_modules = re.sub(r'<script type="text/plain" data-module=.*?</script>', "", text,
                             flags=re.S)
    assert not re.search(r"""\b(?:src|href)\s*=\s*["'](?!data:)""", outside_modules)
    modules = re.findall(r'data-module="([^"]+)"', text)
    assert modules == ["three/core", "three", "three/addons/BufferGeometryUtils.js",
                       "three/addons/SkeletonUtils.js", "three/addons/GLTFLoader.js",
                       "three/addons/OrbitControls.js", "slcompile/preview/signs",
                       "slcompile/preview"]
    # the vendored three.js imports only names the page's import map has
    for source in re.findall(r'data-module="[^"]+">(.*?)</script>', text, re.S):
        for name in re.findall(r"""(?:^|\n)\s*(?:import|export)\b[^;]*?from\s*['"]([^'"]+)['"]""",
                               source):
            assert name in modules, name
    assert text.count("@font-face") == 2 and "data:font/ttf;base64," in text


def test_page_holds_the_compiled_signs_and_letters(page):
    data, gltf = embedded(page)
    animations = {a["name"]: a.get("extras", {}) for a in gltf["animations"]}
    assert [s["name"] for s in data["signs"]] == ["sign-1", "sign-2"]
    assert data["sentence"]["name"] == "sentence"
    assert data["sentence"]["signs"] == ["sign-1", "sign-2"]
    for sign in data["signs"]:
        assert sign["fsw"] == animations[sign["name"]]["source"]
        assert sign["segments"] == animations[sign["name"]]["segments"]
    letters = {row["letter"] for row in data["letters"]}
    assert set("abcdefghijklmnopqrstuvwxyz0123456789") <= letters
    assert {f"letter:{letter}" for letter in letters} | {"sign-1", "sign-2", "sentence"} \
        == set(animations)
    # the letters' own clips have no sentence of their own: one sentence in the file
    assert sum("signs" in extras for extras in animations.values()) == 1


def test_readings_are_what_check_prints(page):
    data, _ = embedded(page)
    printed = run("check", SENTENCE).output.splitlines()
    items = [line.split(": ", 1)[1] for line in printed if line.startswith("  item ")]
    # items 1 and 2 are the signs, item 3 the punctuation (not a clip)
    assert [line for sign in data["signs"] for line in sign["reading"]] == items[:2]
    assert all(sign["problems"] == [] for sign in data["signs"])


def test_symbols_are_sutton_glyphs_placed_as_written(page):
    from fontTools.ttLib import TTFont
    from signwriting.formats.fsw_to_swu import key2id, symbol_fill, symbol_line

    data, _ = embedded(page)
    drawn = [s for row in data["signs"] + data["letters"] for s in row["drawing"]["symbols"]]
    for symbol in drawn:  # the signwriting package's own mapping of keys to glyphs
        assert symbol["line"] == symbol_line(key2id(symbol["key"]))
        assert symbol["fill"] == symbol_fill(key2id(symbol["key"]))
    hello = data["signs"][0]["drawing"]
    assert [(s["key"], s["x"], s["y"]) for s in hello["symbols"]] == [
        ("S14c20", 0, 0), ("S27106", 503 - 481, 489 - 471)]
    text = page.read_text(encoding="utf-8")
    for kind, plane in (("line", LINE_PLANE), ("fill", FILL_PLANE)):
        font = re.search(rf"slcompile-sutton-{kind}';src:url\(data:font/ttf;base64,([^)]+)\)",
                         text).group(1)
        cmap = TTFont(io.BytesIO(base64.b64decode(font))).getBestCmap()
        wanted = {ord(s[kind]) for s in drawn}
        assert wanted <= set(cmap) and all(plane <= code < plane + 0x10000 for code in wanted)
        assert len(cmap) < 2 * len(wanted)  # cut down to the page's symbols


def test_draw_sign_of_punctuation_is_none():
    assert draw_sign("S38800464x496") is None


def test_same_input_same_page(page, tmp_path):
    again = tmp_path / "again.html"
    assert run("preview", SENTENCE, "-o", again).exit_code == 0
    assert again.read_bytes() == page.read_bytes()


def test_usage_and_input_errors(tmp_path):
    assert run("preview", SENTENCE, "-o", tmp_path / "x.glb").exit_code == 2
    assert run("preview", SENTENCE, "--alphabet", "xyz", "-o", tmp_path / "x.html").exit_code == 2
    assert run("preview", "-o", tmp_path / "x.html").exit_code == 2
    bad = tmp_path / "bad.fsw"
    bad.write_text("AS14c20S27106M518x529S14c20481x471S27106503x489\n"
                   "M518x529S14c20481x471S27106503x889\n")
    result = run("preview", bad, "-o", tmp_path / "bad.html")
    assert result.exit_code == 1 and "SW102" in result.output
    assert (tmp_path / "bad.html").exists()  # the good sign is still shown
    nothing = tmp_path / "nothing.fsw"
    nothing.write_text("S38800464x496\n")
    result = run("preview", nothing, "-o", tmp_path / "nothing.html")
    assert result.exit_code == 1 and not (tmp_path / "nothing.html").exists()


# --- the page in a browser ---------------------------------------------------------------------

def browse(page: Path, out: Path, *extra: str) -> dict:
    executable = node()
    if not (NPM / "node_modules" / "playwright-core" / "package.json").exists():
        pytest.fail(f"playwright-core is missing from tools/npm; {INSTALL_HINT}")
    if not shutil.which(CHROMIUM):
        pytest.fail(f"{CHROMIUM} is missing (Debian package chromium); {INSTALL_HINT}")
    out.mkdir(parents=True, exist_ok=True)
    done = subprocess.run([executable, str(PREVIEW_CHECK), str(page), "--out", str(out), *extra],
                          capture_output=True, text=True, timeout=120, cwd=NPM)
    if done.returncode != 0:
        pytest.fail(f"preview_check failed (exit {done.returncode}): {done.stderr}")
    return json.loads(done.stdout)


def drawn_pixels(path: Path) -> np.ndarray:
    """A mask of the screenshot's pixels that are not the 3D view's background."""
    image = np.asarray(Image.open(path).convert("RGB")).astype(int)
    background = np.array([int(BACKGROUND[i:i + 2], 16) for i in (1, 3, 5)])
    return np.abs(image - background).sum(axis=2) > 24


def segment_at(segments: list[dict], time: float) -> dict:
    return next(s for s in segments if s["t0"] <= time < s["t1"])


def test_page_plays_in_chromium_from_file(page, tmp_path):
    result = browse(page, tmp_path)
    data, _ = embedded(page)
    assert result["url"].startswith("file://")
    assert result["console"] == []
    assert "SwiftShader" in (result["webgl"] or "")
    assert {"sign-1", "sign-2", "sentence", "letter:a"} <= set(result["clipNames"])
    assert all(status == "loaded" for _, status in result["fonts"]) and len(result["fonts"]) == 2
    sizes = {"S14c20": 23, "S27106": 15}  # the ISWA widths: the Sutton glyphs, not a fallback
    assert [(g["key"], round(g["width"])) for g in result["glyphs"]] == list(sizes.items())

    # the avatar is drawn
    rest = drawn_pixels(tmp_path / "rest.png")
    assert rest.mean() > 0.05, f"only {rest.mean():.1%} of the view is drawn"

    # space plays the sign; at mid-sign the pose is not the rest pose
    start, after_space, mid = result["start"], result["afterSpace"], result["mid"]
    assert start["clip"] == "sign-1" and not start["playing"]
    assert after_space["playing"]
    assert not mid["playing"] and mid["duration"] / 2 <= mid["time"] < mid["duration"]
    assert np.allclose(start["rWrist"], result["rest"]["r_wrist"])
    moved = np.linalg.norm(np.array(mid["rWrist"]) - result["rest"]["r_wrist"])
    assert moved > 0.1, f"the right wrist moved {moved:.3f} m"
    changed = drawn_pixels(tmp_path / "mid.png") != rest
    assert changed.mean() > 0.005, "the picture did not change at mid-sign"

    # the symbols of the segment being played are highlighted, and only they
    segment = segment_at(data["signs"][0]["segments"], mid["time"])
    assert mid["activeSymbols"] == segment["symbols"]
    assert [(h["sign"], h["index"]) for h in mid["highlighted"]] == [
        ("sign-1", index) for index in segment["symbols"]]
    assert segment["symbols"], "mid-sign falls in a segment that realises symbols"

    # the keyboard: arrows step through the signs (and the sentence, last), space toggles,
    # enter is the sentence
    assert result["afterRight"]["clip"] == "sign-2" and result["afterRight"]["playing"]
    assert result["afterLeft"]["clip"] == "sign-1" and result["afterLeft"]["playing"]
    assert result["afterWrap"]["clip"] == "sentence"  # before the first, the last
    assert not result["afterLeftSpace"]["playing"]
    assert result["afterEnter"]["clip"] == "sentence" and result["afterEnter"]["playing"]

    # typing fingerspells: the letters in turn, letter to letter without going back to rest
    typing, second, spelled = result["afterTyping"], result["secondLetter"], result["spelled"]
    assert typing["spelled"] == "ab" and typing["clip"] == "letter:a" and typing["playing"]
    assert second["clip"] == "letter:b" and second["spellingAt"] == 1
    away = np.linalg.norm(np.array(second["rWrist"]) - result["rest"]["r_wrist"])
    assert away > 0.1, "between the letters the hand went back to rest"
    assert spelled["clip"] == "letter:b" and not spelled["playing"]
    assert result["side"]["view"] == "side"


def test_page_loads_from_a_static_server(page, tmp_path):
    result = browse(page, tmp_path, "--http", "--load-only")
    assert result["url"].startswith("http://127.0.0.1:")
    assert result["console"] == [] and result["start"]["ready"]
    assert drawn_pixels(tmp_path / "rest.png").mean() > 0.05
