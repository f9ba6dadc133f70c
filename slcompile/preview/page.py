"""The preview page (``slcompile preview``): compiled signs, their SignWriting and their readings,
and the avatar that plays them, in one self-contained HTML file.

Owns what goes into the page and how: the signs are compiled as ``slcompile compile`` would
(a text's ``sentence`` too), the letters of a manual alphabet are compiled beside them as clips
``letter:<letter>`` (no sentence of their own) for fingerspelling from the keyboard, everything
is emitted as one .glb embedded in base64; each sign's reading is the text of
``slcompile check``; the Sutton fonts are embedded cut down to the symbols shown; three.js comes
from the copy in ``vendor/three`` (``tools/vendor_three.py``), each module inlined and loaded
from a blob: URL through an import map, so the page works from ``file://`` and offline.  The
browser side is ``template/preview.js``.  The same input and options give the same bytes.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import json
import re
from importlib import resources
from typing import NamedTuple, Sequence

from slcompile.avatars import Avatar
from slcompile.compiler import body_model, emit_on, fingerspelling
from slcompile.emit.gltf import GltfOutput
from slcompile.errors import Diagnostic
from slcompile.ir.sign import Document
from slcompile.lexicon.alphabets import load_alphabet
from slcompile.pipeline import CompileOptions, _parts, check, compile_documents
from slcompile.preview.signwriting import draw_sign, font_subsets

LETTER_PREFIX = "letter:"
BACKGROUND = "#e8ecef"
"""The 3D view's clear colour (the tests count the pixels that differ from it)."""
MODULES = (  # import-map name -> file of this package; the app last
    ("three/core", "vendor/three/three.core.js"),
    ("three", "vendor/three/three.module.js"),
    ("three/addons/BufferGeometryUtils.js", "vendor/three/BufferGeometryUtils.js"),
    ("three/addons/SkeletonUtils.js", "vendor/three/SkeletonUtils.js"),
    ("three/addons/GLTFLoader.js", "vendor/three/GLTFLoader.js"),
    ("three/addons/OrbitControls.js", "vendor/three/OrbitControls.js"),
    ("slcompile/preview/signs", "template/signs.js"),
    ("slcompile/preview", "template/preview.js"),
)
_HEADER = r"#(\d+)(?: |$)"
_ITEM = re.compile(r"  item (\d+): (.*)")


class Preview(NamedTuple):
    """A built page: the HTML, every diagnostic by document, the signs not compiled, the
    number of sign clips (without the letters)."""

    html: str
    per_document: tuple[tuple[Diagnostic, ...], ...]
    failed: tuple[str, ...]
    clips: int

    @property
    def diagnostics(self) -> tuple[Diagnostic, ...]:
        return tuple(d for found in self.per_document for d in found)


def build_preview(documents: Sequence[Document], texts: Sequence[str | None], *,
                  avatar: Avatar, mesh: bool = True,
                  options: CompileOptions = CompileOptions(), alphabet: str = "ase",
                  title: str = "slcompile preview") -> Preview:
    """The page of ``documents`` (``texts`` their source texts, for the readings' diagnostics)
    on ``avatar``, with the letters of manual alphabet ``alphabet`` for fingerspelling.
    KeyError for an unknown alphabet; FontsMissing without the ``signwriting`` package."""
    body = body_model(avatar)
    compiled = compile_documents(documents, body, options)
    taken = {clip.name for clip in compiled.clips}
    letters_document = _letters_document(alphabet, taken)
    letters = compile_documents([letters_document], body,
                                CompileOptions(fps=options.fps, speed=options.speed,
                                               left_handed=options.left_handed, sentence=False))
    clips = compiled.clips + letters.clips
    gltf, per_document = emit_on(avatar, clips, compiled.per_document, mesh=mesh)
    extras = {animation["name"]: animation.get("extras", {})
              for animation in gltf.document.get("animations", ())}
    signs, sentence = _signs(documents, texts, compiled.clips, extras, options.left_handed)
    alphabet_info = load_alphabet(alphabet)
    letter_rows = []
    for clip in letters.clips:
        drawing = draw_sign(extras[clip.name]["source"])
        letter_rows.append({"letter": clip.name[len(LETTER_PREFIX):], "clip": clip.name,
                            "segments": extras[clip.name]["segments"],
                            "drawing": drawing.as_dict() if drawing else None})
    data = {"title": title, "background": BACKGROUND, "alphabet": alphabet,
            "alphabetName": alphabet_info.name, "signs": signs, "sentence": sentence,
            "letters": letter_rows, "mesh": mesh}
    drawings = [draw_sign(row["fsw"]) for row in signs]
    drawings += [draw_sign(extras[row["clip"]]["source"]) for row in letter_rows]
    page = _page(title, data, font_subsets(d for d in drawings if d), gltf)
    sign_clips = len(compiled.clips)
    return Preview(page, per_document, compiled.failed, sign_clips)


def _letters_document(alphabet: str, taken: set[str]) -> Document:
    """The single-character letters of ``alphabet`` (those a key can type), each an entry
    glossed ``letter:<letter>``; letters whose name a sign already has are left out."""
    keys = sorted(key for key in load_alphabet(alphabet).letters
                  if len(key) == 1 and not key.isspace())
    document = fingerspelling(" ".join(keys), alphabet)
    entries = tuple(entry._replace(glosses=(LETTER_PREFIX + entry.glosses[0],))
                    for entry in document.entries
                    if LETTER_PREFIX + entry.glosses[0] not in taken)
    return document._replace(entries=entries)


def _signs(documents, texts, clips, extras, left_handed) -> tuple[list[dict], dict | None]:
    """The page's rows of the sign clips (in clip order) and of the sentence clip, if any."""
    where: dict[str, tuple[int, int, int]] = {}
    for part in _parts(documents):
        for (entry, position), name in part.names.items():
            where[name] = (part.document, entry, position)
    readings = [_readings(document, text, left_handed)
                for document, text in zip(documents, texts)]
    rows, sentence = [], None
    for clip in clips:
        info = extras[clip.name]
        if clip.name not in where:  # the sentence: its signs are the rows before it
            sentence = {"name": clip.name, "segments": info["segments"],
                        "signs": [sign["name"] for sign in info.get("signs", ())]}
            continue
        document, entry, position = where[clip.name]
        lines, problems = readings[document]
        drawing = draw_sign(info["source"])
        rows.append({"name": clip.name, "gloss": info.get("gloss"), "entry": info.get("entry"),
                     "fsw": info["source"], "segments": info["segments"],
                     "clamped": info.get("clamped", 0),
                     "drawing": drawing.as_dict() if drawing else None,
                     "reading": lines.get((entry, position + 1), []),
                     "problems": problems.get(entry, [])})
    return rows, sentence


def _readings(document: Document, text: str | None, left_handed: bool):
    """Each sign's reading in words, as ``slcompile check`` prints it: lines by
    (entry number, item number from 1), and the diagnostics' lines by entry number."""
    from slcompile.cli import _check_text  # the command's own report, not a second copy

    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        _check_text(check(document, left_handed=left_handed), text, problems_only=False)
    header = re.compile(re.escape(document.name) + _HEADER)
    lines: dict[tuple[int, int], list[str]] = {}
    problems: dict[int, list[str]] = {}
    entry = None
    for line in printed.getvalue().splitlines():
        found = header.match(line)
        if found:
            entry = int(found.group(1))
            continue
        if line.startswith(document.name + ": "):  # the summary line
            entry = None
            continue
        item = _ITEM.fullmatch(line)
        if entry is not None and item:
            lines.setdefault((entry, int(item.group(1))), []).append(item.group(2))
        elif entry is not None:
            problems.setdefault(entry, []).append(line)
    return lines, problems


def _package_text(path: str) -> str:
    return resources.files("slcompile.preview").joinpath(path).read_text(encoding="utf-8")


def _script_safe(text: str) -> str:
    """Text that cannot end or comment out the <script> element it is put in."""
    return text.replace("</", "<\\/").replace("<!--", "<\\u0021--")


def _page(title: str, data: dict, fonts: dict[str, str], gltf: GltfOutput) -> str:
    modules = []
    for name, path in MODULES:
        source = _package_text(path)
        if "</script" in source.lower() or "<!--" in source:
            raise ValueError(f"{path} cannot be inlined in a <script> element")
        modules.append(f'<script type="text/plain" data-module="{name}">\n{source}\n</script>')
    font_faces = "".join(
        f"@font-face{{font-family:'slcompile-sutton-{kind}';"
        f"src:url(data:font/ttf;base64,{fonts[kind]}) format('truetype');}}\n"
        for kind in ("line", "fill"))
    parts = {
        "<!--SLCOMPILE:TITLE-->": html.escape(title),
        "/*SLCOMPILE:FONTS*/": font_faces,
        "/*SLCOMPILE:CSS*/": _package_text("template/preview.css"),
        "<!--SLCOMPILE:DATA-->": _script_safe(json.dumps(data, sort_keys=True,
                                                         ensure_ascii=False)),
        "<!--SLCOMPILE:GLB-->": base64.b64encode(gltf.glb()).decode("ascii"),
        "<!--SLCOMPILE:MODULES-->": "\n".join(modules),
    }
    page = _package_text("template/preview.html")
    for marker, value in parts.items():
        if page.count(marker) != 1:
            raise ValueError(f"template/preview.html must hold {marker} once")
    # one pass, so that nothing substituted is searched for markers again
    pattern = re.compile("|".join(re.escape(marker) for marker in parts))
    return pattern.sub(lambda found: parts[found.group(0)], page)
