"""Shared fixtures: where the repository and the shared data are, and golden-file helpers."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CASES = REPO / "tests" / "cases"
SHARED = Path(os.environ.get("SLCOMPILE_SHARED", REPO.parent / "shared"))
DEV_DICTIONARY = SHARED / "data" / "sgn4-dictionary-us.dev.spml"
COMMON_SIGNS = SHARED / "data" / "common_asl_examples_from_sgn4.json"
UPDATE_GOLDEN = os.environ.get("SLCOMPILE_UPDATE_GOLDEN") == "1"


def shared_file(path: Path) -> Path:
    """A file of ../shared/data; its absence is a failure, not a skip (CI has it)."""
    if not path.exists():
        pytest.fail(f"shared data {path} is missing; set SLCOMPILE_SHARED to the shared folder")
    return path


def calls_while_compiling(owner: type, name: str, entries: int) -> list[tuple]:
    """Every call of ``owner.name`` that compiling the dev dictionary's first ``entries``
    entries makes (in this process): (instance, args, kwargs, result) each, for holding a
    kernel to its reference on real data."""
    from slcompile.compiler import choose_avatar
    from slcompile.pipeline import CompileOptions, compile_documents
    from slcompile.solve.body import BodyModel
    from slcompile.syntax import parse

    text = shared_file(DEV_DICTIONARY).read_text(encoding="utf-8")
    document = parse(text, name=DEV_DICTIONARY.name)
    document = document._replace(entries=document.entries[:entries])
    calls = []
    method = getattr(owner, name)

    def recorded(self, *args, **kwargs):
        found = method(self, *args, **kwargs)
        calls.append((self, args, kwargs, found))
        return found

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(owner, name, recorded)
        compile_documents([document], BodyModel(choose_avatar("man").skeleton),
                          CompileOptions(jobs=1))
    return calls


@pytest.fixture(scope="session")
def common_signs() -> list[dict]:
    return json.loads(shared_file(COMMON_SIGNS).read_text())


def check_golden(path: Path, actual: str) -> None:
    """Compare ``actual`` with the golden file ``path``; SLCOMPILE_UPDATE_GOLDEN=1 rewrites it."""
    if UPDATE_GOLDEN or not path.exists():
        if not UPDATE_GOLDEN:
            pytest.fail(f"golden file {path} is missing; run with SLCOMPILE_UPDATE_GOLDEN=1")
        path.write_text(actual, encoding="utf-8")
    assert actual == path.read_text(encoding="utf-8"), f"output differs from {path}"


# CI runs are reproducible (the same examples every run); local runs explore new ones.
from hypothesis import settings  # noqa: E402

settings.register_profile("ci", derandomize=True, print_blob=True, deadline=None)
settings.register_profile("dev", deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")


# Reports that tests want shown at the end of the run (the conformance pass rates).
_SUMMARIES: list[tuple[str, str]] = []


@pytest.fixture
def show_in_summary():
    """Call with (title, text) to print the text in pytest's terminal summary."""
    return lambda title, text: _SUMMARIES.append((title, text))


def pytest_terminal_summary(terminalreporter):
    for title, text in _SUMMARIES:
        terminalreporter.section(title)
        terminalreporter.write_line(text)
