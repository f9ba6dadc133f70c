"""The project's own conformance test (issue #5): compile the whole dev dictionary and the 30
common signs, judge every clip with :mod:`slcompile.conformance` (what a signer would see,
measured on the written glTF), print each rule's pass rate and hold it to its floor.

The floors are what the compiler reaches today, a little below, so that no change makes it
worse unnoticed; the issue's target is 95% on every rule, and the floors hold it where the
rate has room.  Of the common signs, EAT's fingers are written to the side at the mouth, which
the arm reaches only with the wrist far forward (a different place to a signer), so fingers are
41 of 42 there.  The rates are printed in the terminal summary.
"""

from __future__ import annotations

import pytest

from conftest import DEV_DICTIONARY, shared_file
from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance import format_report, judge
from slcompile.pipeline import CompileOptions
from slcompile.syntax import parse

DICTIONARY_FLOORS = {"palm": 0.97, "fingers": 0.97, "handshape": 0.995, "location": 0.96,
                     "movement": 0.97, "contact": 0.965, "face": 0.99, "plausibility": 0.995,
                     "timing": 0.99}
COMMON_FLOORS = {"palm": 0.95, "fingers": 0.95, "handshape": 1.0, "location": 1.0,
                 "movement": 1.0, "contact": 1.0, "face": 1.0, "plausibility": 1.0,
                 "timing": 1.0}


def rates(report) -> dict[str, float]:
    return {name: result.rate for name, result in report.rules.items() if result.judged}


@pytest.fixture(scope="module")
def dictionary_report():
    text = shared_file(DEV_DICTIONARY).read_text(encoding="utf-8")
    output = compile_to_gltf([parse(text)], avatar=choose_avatar("man"), mesh=False,
                             options=CompileOptions(jobs=2))
    assert output.clips == 10_429, "every dictionary sign with something to do is compiled"
    return judge(output.gltf.glb())


def test_dev_dictionary_meets_its_floors(dictionary_report, show_in_summary):
    show_in_summary("conformance: dev dictionary", format_report(dictionary_report, examples=2))
    found = rates(dictionary_report)
    low = {rule: (found.get(rule), floor) for rule, floor in DICTIONARY_FLOORS.items()
           if found.get(rule, 0.0) < floor}
    assert not low, f"rules below their floor (rate, floor): {low}"
    assert not dictionary_report.errors


def test_common_signs_meet_their_floors(common_signs, show_in_summary):
    text = "\n".join(sign["fsw"] for sign in common_signs)
    output = compile_to_gltf([parse(text, fmt="fsw")], avatar=choose_avatar("man"), mesh=False)
    report = judge(output.gltf.glb())
    show_in_summary("conformance: 30 common signs", format_report(report, examples=2))
    found = rates(report)
    low = {rule: (found.get(rule), floor) for rule, floor in COMMON_FLOORS.items()
           if found.get(rule, 0.0) < floor}
    assert not low, f"rules below their floor (rate, floor): {low}"
    assert report.sentences == 1
