"""The Python API (``slcompile.compile``, ``build``, ``build_file``, ``parse``, ``analyse``,
``Options``, ``CompileError``): docs/api.md's examples, and that the command line gives the
same bytes as the API."""

from __future__ import annotations

import dataclasses
import doctest
import io

import pytest
from click.testing import CliRunner

import slcompile
from conftest import REPO
from slcompile.cli import main

HELLO = "AS14c20S27106M518x529S14c20481x471S27106503x489"
BAD = "M518x529S14c20481x471S27106503x889"
SKELETON = slcompile.Options(mesh=False)


def test_the_documented_examples_run():
    result = doctest.testfile(str(REPO / "docs" / "api.md"), module_relative=False,
                              optionflags=doctest.ELLIPSIS)
    assert result.attempted > 20 and result.failed == 0


def test_public_names():
    for name in ("compile", "build", "build_file", "parse", "analyse", "Options",
                 "CompileError", "Build"):
        assert name in slcompile.__all__ and hasattr(slcompile, name)
    assert issubclass(slcompile.CompileError, slcompile.SlcompileError)


def test_options_are_frozen_and_checked():
    options = slcompile.Options()
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.fps = 60  # type: ignore[misc]
    for bad in ({"fps": 0}, {"speed": 11}, {"jobs": 0}):
        with pytest.raises(ValueError):
            slcompile.Options(**bad)
    assert options.pipeline_options(sentence=False).sentence is False


def test_every_kind_of_source(tmp_path):
    path = tmp_path / "hello.fsw"
    path.write_text(HELLO + "\n")
    from_text = slcompile.compile(HELLO, options=SKELETON)
    assert slcompile.compile(path, options=SKELETON) == from_text
    assert slcompile.compile((HELLO + "\n").encode(), options=SKELETON) == from_text
    assert slcompile.compile(slcompile.parse(HELLO), options=SKELETON) == from_text
    assert slcompile.parse(path).name == str(path)
    assert slcompile.parse(b"\xff\xfe").diagnostics[0].code == "SW002"
    with pytest.raises(TypeError):
        slcompile.parse(42)  # type: ignore[arg-type]


def test_the_command_line_writes_what_the_api_returns(tmp_path):
    out = tmp_path / "two.glb"
    result = CliRunner().invoke(main, ["compile", "--fsw", HELLO, "--fsw", HELLO, "--fps", "60",
                                       "--no-mesh", "-o", str(out)])
    assert result.exit_code == 0, result.output
    documents = [slcompile.parse(HELLO, name="--fsw#1"), slcompile.parse(HELLO, name="--fsw#2")]
    options = dataclasses.replace(SKELETON, fps=60)
    assert out.read_bytes() == slcompile.compile(documents, options=options)
    assert slcompile.compile(documents, options=options, output=tmp_path / "api.glb") == \
        tmp_path / "api.glb"
    assert (tmp_path / "api.glb").read_bytes() == out.read_bytes()


def test_errors_raise_with_their_diagnostics_and_write_nothing(tmp_path):
    target = tmp_path / "out.glb"
    with pytest.raises(slcompile.CompileError) as caught:
        slcompile.compile([HELLO, BAD], options=SKELETON, output=target)
    assert [d.code for d in caught.value.diagnostics] == ["SW102"]
    assert caught.value.result.clips == 1
    assert not list(tmp_path.iterdir())  # neither the file nor its temporary
    with pytest.raises(slcompile.CompileError) as caught:
        slcompile.compile(HELLO, options=slcompile.Options(avatar="no-such-avatar"))
    assert caught.value.diagnostics[0].code == "SW403"
    with pytest.raises(slcompile.CompileError) as caught:
        slcompile.compile("")
    assert caught.value.diagnostics[0].code == "SW003"


def test_build_reports_and_build_file_streams(tmp_path):
    result = slcompile.build([HELLO, BAD], options=SKELETON)
    assert (result.clips, result.ok, result.gltf is not None) == (1, False, True)
    out = io.BytesIO()
    written = slcompile.build_file([HELLO, BAD], out, options=SKELETON)
    assert written.size == len(out.getvalue()) and out.getvalue() == result.gltf.glb()
    text = slcompile.build_file(HELLO, tmp_path / "h.gltf", options=SKELETON)
    assert text.ok and (tmp_path / "h.gltf").read_text().startswith('{"accessors"')
    nothing = slcompile.build_file(BAD, tmp_path / "none.glb", options=SKELETON)
    assert nothing.clips == 0 and not (tmp_path / "none.glb").exists()


def test_analyse_reads_each_sign():
    checked = slcompile.analyse(HELLO + " " + HELLO)
    assert sorted(checked.readings) == [(1, 0), (1, 1)]
    assert not checked.document.diagnostics


def test_atomic_write_replaces_whole_or_leaves_the_old_file(tmp_path, monkeypatch):
    from pathlib import Path

    from slcompile.api import atomic_write

    path = tmp_path / "out.glb"
    atomic_write(path, b"first")
    atomic_write(path, b"second")
    assert path.read_bytes() == b"second" and sorted(tmp_path.iterdir()) == [path]

    def broken(self, target):
        raise OSError("no room")

    monkeypatch.setattr(Path, "replace", broken)
    with pytest.raises(OSError, match="no room"):
        atomic_write(path, b"third")
    assert path.read_bytes() == b"second" and sorted(tmp_path.iterdir()) == [path]
