"""Real data: the whole ASL dev dictionary (SPML, 10,708 entries) is read with no crash, every
entry is read or reported, and the counts are what this dictionary holds."""

import re
from collections import Counter

import pytest

from conftest import DEV_DICTIONARY, shared_file
from slcompile.syntax import parse
from slcompile.syntax.fsw import compose_text
from slcompile.syntax.lint import lint


@pytest.fixture(scope="module")
def dictionary():
    text = shared_file(DEV_DICTIONARY).read_text(encoding="utf-8")
    return text, parse(text, name=DEV_DICTIONARY.name)


def test_every_entry_is_read_or_reported(dictionary):
    text, document = dictionary
    ids_in_file = re.findall(r'<entry id="([^"]*)"', text)
    assert len(ids_in_file) == 10708
    assert [e.id for e in document.entries] == ids_in_file
    assert [e.number for e in document.entries] == list(range(1, 10709))
    reported = {d.entry for d in document.diagnostics}
    assert all(entry.items or entry.number in reported for entry in document.entries)


def test_counts(dictionary):
    """Counts made independently with lxml and the loose FSW pattern of signwriting-notes.md
    §5.1: 10,478 entries have an FSW term (one of them with a location symbol in its box, SW103),
    230 have none (SW205), 10,490 have a non-FSW term (a gloss)."""
    _, document = dictionary
    assert document.format == "spml"
    assert sum(1 for e in document.entries if e.signs) == 10477
    assert sum(len(e.signs) for e in document.entries) == 10477
    assert sum(1 for e in document.entries if e.glosses) == 10490
    assert Counter(d.code for d in document.diagnostics) == {"SW205": 230, "SW103": 1}
    assert Counter(s.box for e in document.entries for s in e.signs) == {"M": 10476, "L": 1}


def test_signs_compose_to_their_terms(dictionary):
    text, document = dictionary
    for entry in document.entries:
        if entry.signs:
            sign = entry.signs[0]
            assert compose_text(entry.items) == text[sign.span.start : sign.span.end]


def test_symbols_of_the_dictionary(dictionary):
    _, document = dictionary
    kinds = Counter(s.kind for e in document.entries for g in e.signs for s in g.symbols)
    assert sum(kinds.values()) == 50033  # 50,038 in all, less the 5 of the one bad sign
    assert kinds["hand"] > kinds["movement"] > kinds["head"] > kinds["dynamic"]


def test_lint_finds_the_stale_maximum_coordinates(dictionary):
    _, document = dictionary
    linted = lint(document)
    assert Counter(d.code for d in linted.diagnostics)["SW105"] == 14


def test_every_sign_is_analysed(dictionary):
    """Issue #4: every sign of the dev dictionary is analysed without a crash; readings and
    warnings by code, and every unrealised symbol has a warning."""
    from slcompile.pipeline import check

    _, document = dictionary
    checked = check(document)
    assert len(checked.readings) == 10477
    counts = Counter(d.code for d in checked.document.diagnostics)
    # SW305 (out of reach): 111 while every hand was read against the first head circle and
    # one at its own shoulder at the shoulder; 92 against the nearest circle, in front of it;
    # 77 with neutral space ending at the stomach (no hand written far below held at the hips);
    # SW304 307 -> 491 (SW302 346 -> 338) with a shape pointing out of its half read as the
    # other hand
    assert counts == {"SW302": 338, "SW304": 491, "SW205": 230, "SW306": 153, "SW303": 14,
                      "SW305": 77, "SW301": 89, "SW307": 20, "SW105": 14, "SW103": 1}
    warned = {(d.entry, d.span.start) for d in checked.document.diagnostics if d.span}
    for (number, position), reading in checked.readings.items():
        sign = document.entries[number - 1].items[position]
        symbols = sign.symbols
        assert all((number, symbols[i].span.start) in warned for i in reading.unrealised)
