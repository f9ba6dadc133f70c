"""The XML readers: SPML, SWML-S, SBML, SWML 1.0-d2 and KSW signbox XML.

Golden fixtures live in ``tests/cases/xml/`` (``NAME`` and ``NAME.expected.json``; rewrite the
expectations with ``SLCOMPILE_UPDATE_GOLDEN=1`` after checking the change is right).
"""

from __future__ import annotations

import json
import pathlib

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from conftest import DEV_DICTIONARY, REPO, check_golden, shared_file
from slcompile.errors import CODES
from slcompile.ir.sign import Document, Sign
from slcompile.ir.symbols import iswa2010
from slcompile.syntax import detect_format, fsw, parse
from slcompile.syntax.xmlformats import READERS, detect_xml_format, parse_xml

CASES = REPO / "tests" / "cases" / "xml"
EXAMPLES = REPO / "examples"
HELLO = "AS14c20S27106M518x529S14c20481x471S27106503x489"
HELLO_BOX = "M518x529S14c20481x471S27106503x489"
XML_FORMATS = tuple(READERS)


def read(path: pathlib.Path) -> str:
    return path.read_text(encoding="utf-8")


def codes(doc: Document) -> list[str]:
    return [d.code for d in doc.diagnostics]


def summary(doc: Document) -> dict:
    return {
        "format": doc.format,
        "entries": [
            {"number": e.number, "id": e.id, "glosses": list(e.glosses),
             "definitions": list(e.definitions), "sources": list(e.sources),
             "line": e.span.line, "column": e.span.column, "fsw": fsw.compose_text(e.items)}
            for e in doc.entries],
        "diagnostics": [
            {"code": d.code, "severity": d.severity.value, "entry": d.entry,
             "line": d.span.line if d.span else None, "column": d.span.column if d.span else None}
            for d in doc.diagnostics],
    }


def check_invariants(doc: Document, text: str) -> None:
    """What every Document from every input must satisfy."""
    assert isinstance(doc, Document)
    assert [e.number for e in doc.entries] == list(range(1, len(doc.entries) + 1))
    for d in doc.diagnostics:
        assert d.code in CODES, d
        if d.span is not None:
            assert 0 <= d.span.start <= d.span.end <= len(text), d
            assert d.span.line >= 1
        if d.entry is not None:
            assert 1 <= d.entry <= len(doc.entries), d
    for e in doc.entries:
        assert 0 <= e.span.start <= e.span.end <= len(text)
        for item in e.items:
            if isinstance(item, Sign):
                assert 250 <= item.max_x <= 749 and 250 <= item.max_y <= 749
                for symbol in item.symbols:
                    assert iswa2010().is_valid(symbol.key)
                    assert 250 <= symbol.x <= 749 and 250 <= symbol.y <= 749


# --- golden fixtures ---

FIXTURES = sorted(p for p in CASES.iterdir() if not p.name.endswith(".json"))


@pytest.mark.parametrize("path", FIXTURES, ids=lambda p: p.name)
def test_golden(path: pathlib.Path) -> None:
    text = read(path)
    doc = parse(text, name=path.name)
    check_invariants(doc, text)
    got = json.dumps(summary(doc), indent=1, ensure_ascii=False) + "\n"
    check_golden(path.with_name(path.name + ".expected.json"), got)


# --- examples: the same sign from FSW and from every XML form ---

EXAMPLE_FORMATS = {
    "hello.spml": ("spml", HELLO),
    "hello.ksw.xml": ("ksw", HELLO),
    # SWML-S, SBML and SWML have no temporal prefix
    "hello.swml-s.xml": ("swml-s", HELLO_BOX),
    "hello.sbml": ("sbml", HELLO_BOX),
    "hello.swml.xml": ("swml", HELLO_BOX),
}


@pytest.mark.parametrize("name", sorted(EXAMPLE_FORMATS))
def test_example_equals_fsw(name: str) -> None:
    fmt, fsw_text = EXAMPLE_FORMATS[name]
    text = read(EXAMPLES / name)
    assert detect_format(text) == fmt
    doc = parse(text, name=name)
    assert doc.diagnostics == ()
    assert doc.format == fmt
    (entry,) = doc.entries
    (sign,) = entry.items
    assert sign == fsw.parse_fsw(fsw_text).entries[0].items[0]
    assert fsw.compose_sign(sign) == fsw_text
    if fmt != "ksw":
        assert entry.glosses == ("hello",)
    if fmt == "spml":
        assert entry.id == "2253"


def test_example_spans_point_at_symbols() -> None:
    text = read(EXAMPLES / "hello.swml-s.xml")
    sign = parse(text).entries[0].items[0]
    for symbol in sign.symbols:
        assert text[symbol.span.start:symbol.span.end].startswith("<symbol ")
        assert text[symbol.span.start:symbol.span.end].endswith("</symbol>")
    text = read(EXAMPLES / "hello.ksw.xml")
    sign = parse(text).entries[0].items[0]
    assert [text[s.span.start:s.span.end] for s in sign.sequence] == ["S14c20", "S27106"]
    line = text.split("\n")[sign.sequence[1].span.line - 1]
    assert line[sign.sequence[1].span.column - 1:].startswith("S27106</seq>")


def test_sbml_reads_swml_s_when_named() -> None:
    text = read(EXAMPLES / "hello.swml-s.xml")
    doc = parse(text, fmt="sbml")
    assert doc.format == "sbml" and doc.diagnostics == ()
    assert doc.entries[0].items[0] == fsw.read_sign(HELLO_BOX)


# --- random signs through every format ---

def _valid_keys() -> list[str]:
    table = iswa2010()
    return sorted(k for k in table.sizes if table.base(k).kind not in ("punctuation", "location"))


KEYS = _valid_keys()


@st.composite
def signs(draw) -> tuple[str, list[tuple[str, int, int]], list[str], str]:
    table = iswa2010()
    count = draw(st.integers(0, 6))
    symbols = []
    for _ in range(count):
        key = draw(st.sampled_from(KEYS))
        width, height = table.size(key)
        x = draw(st.integers(250, 749 - width))
        y = draw(st.integers(250, 749 - height))
        symbols.append((key, x, y))
    prefix = draw(st.lists(st.sampled_from(KEYS), max_size=4))
    box = draw(st.sampled_from("LMR"))
    return box, symbols, prefix, ""


def _max(symbols: list[tuple[str, int, int]]) -> tuple[int, int]:
    table = iswa2010()
    if not symbols:
        return 500, 500
    return (max(x + table.size(k)[0] for k, x, _ in symbols),
            max(y + table.size(k)[1] for k, _, y in symbols))


def _fsw(box: str, symbols, prefix) -> str:
    mx, my = _max(symbols)
    head = "A" + "".join(prefix) if prefix else ""
    return f"{head}{box}{mx}x{my}" + "".join(f"{k}{x}x{y}" for k, x, y in symbols)


def _ksw(box: str, symbols, prefix) -> str:
    mx, my = _max(symbols)
    lane = {"L": "Left", "M": "middle", "R": "right"}[box]
    body = "".join(f"<seq>{k}</seq>" for k in prefix)
    body += "".join(f'<sym left="{x - 500}" top="{y - 500}">{k}</sym>' for k, x, y in symbols)
    return f'<signbox lane="{lane}" max_x="{mx - 500}" max_y="{my - 500}">{body}</signbox>'


def _swmls(box: str, symbols, root: str = 'swml dialect="S"') -> str:
    lane = {"L": "-1", "M": "0", "R": "1"}[box]
    table = iswa2010()
    body = "".join(f'<symbol x="{x - 375}" y="{y - 375}">{table.symid_from_key(k)}</symbol>'
                   for k, x, y in symbols)
    tag = root.split()[0]
    return f'<{root}><sign lane="{lane}"><gloss>g</gloss>{body}</sign></{tag}>'


def _swml(symbols) -> str:
    table = iswa2010()
    body = []
    for k, x, y in symbols:
        base = table.base(k).symid
        fill, rotation = int(k[4]) + 1, int(k[5], 16)
        body.append(f'<symbol x="{x}" y="{y}"><shape number="{base}" variation="{base[-2:]}" '
                    f'fill="{fill}"/><transformation rotation="{rotation % 8 + 1}" '
                    f'flop="{rotation // 8}"/></symbol>')
    return ('<swml version="1.0-d2" symbolset="ISWA-2010"><sw_table><table_length>1'
            '</table_length><table_entry><sign_box>' + "".join(body) +
            '</sign_box><gloss>g</gloss></table_entry></sw_table></swml>')


@settings(max_examples=150, deadline=None)
@given(signs())
def test_random_signs_equal_across_formats(drawn) -> None:
    box, symbols, prefix, _ = drawn
    with_prefix = fsw.read_sign(_fsw(box, symbols, prefix))
    without = fsw.read_sign(_fsw(box, symbols, []))
    middle = fsw.read_sign(_fsw("M", symbols, []))
    spml = f"<spml><entry id='1'><term>{_fsw(box, symbols, prefix)}</term></entry></spml>"
    cases = [
        ("spml", spml, with_prefix),
        ("ksw", _ksw(box, symbols, prefix), with_prefix),
        ("swml-s", _swmls(box, symbols), without),
        ("sbml", _swmls(box, symbols, "sbml"), without),
        ("swml", _swml(symbols), middle),
    ]
    for fmt, text, expected in cases:
        doc = parse_xml(text, "<t>", fmt)
        assert doc.diagnostics == (), (fmt, text, doc.diagnostics)
        assert doc.entries[0].items == (expected,), (fmt, text)


# --- detection ---

@pytest.mark.parametrize("head, fmt", [
    ('<?xml version="1.0"?>\n<!-- c --><spml>', "spml"),
    ('\ufeff<?xml version="1.0"?><!DOCTYPE spml SYSTEM "x.dtd"><spml type="sgn">', "spml"),
    ('<swml dialect="S" version="1.1">', "swml-s"),
    ("<swml dialect='s'>", "swml-s"),
    ('<swml version="1.0-d2" symbolset="SSS-1995">', "swml"),
    ("<swml>", "swml"),
    ("<sbml>", "sbml"),
    ('<signbox max_x="8" max_y="15">', "ksw"),
    ("<punc>S38800</punc>", "ksw"),
    ("<ksw/>", "ksw"),
    ("<?pi x?>\n<html>", None),
    ("<!-- never ends", None),
    ("<", None),
])
def test_detect(head: str, fmt: str | None) -> None:
    assert detect_xml_format(head) == fmt


def test_detect_does_not_need_the_whole_document() -> None:
    assert detect_xml_format('<spml type="sgn"><entry><term>M5') == "spml"


# --- refusals and bad input: stable codes, lines, never an exception ---

BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE spml [
 <!ENTITY lol "lol">
 <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
 <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
 <!ENTITY lol4 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
 <!ENTITY lol5 "&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;">
 <!ENTITY lol6 "&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;">
 <!ENTITY lol7 "&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;">
 <!ENTITY lol8 "&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;">
 <!ENTITY lol9 "&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;">
]>
<spml><entry><term>&lol9;</term></entry></spml>
"""

EXTERNAL_ENTITY = """<?xml version="1.0"?>
<!DOCTYPE spml [<!ENTITY secret SYSTEM "file:///etc/passwd">]>
<spml><entry id="1"><term>M518x529S14c20481x471</term><term>&secret;</term></entry></spml>
"""

PARAMETER_ENTITY = """<?xml version="1.0"?>
<!DOCTYPE spml SYSTEM "http://www.signpuddle.net/spml_1.6.dtd" [
  <!ENTITY % remote SYSTEM "http://example.invalid/evil.dtd"> %remote;
]>
<spml/>
"""


@pytest.mark.parametrize("text", [BILLION_LAUGHS, EXTERNAL_ENTITY, PARAMETER_ENTITY],
                         ids=["billion-laughs", "external-entity", "parameter-entity"])
def test_internal_subset_refused(text: str) -> None:
    doc = parse_xml(text, "<t>", "spml")
    assert codes(doc) == ["SW203"]
    assert doc.entries == ()
    assert doc.diagnostics[0].span.line == 2
    assert "passwd" not in repr(doc) and "root:" not in repr(doc)


def test_undeclared_entity_is_not_well_formed() -> None:
    doc = parse_xml("<spml>\n<entry><term>&secret;</term></entry></spml>", "<t>", "spml")
    assert codes(doc) == ["SW200"]
    assert doc.diagnostics[0].span.line == 2


def test_external_doctype_is_ignored() -> None:
    text = read(EXAMPLES / "hello.spml")
    assert "spml_1.6.dtd" in text
    doc = parse_xml(text, "<t>", "spml")
    assert doc.diagnostics == ()


@pytest.mark.parametrize("depth", [65, 100, 300, 5000])
def test_too_deep(depth: int) -> None:
    text = "<spml><entry><text>" + "<b>" * depth + "</b>" * depth + "</text></entry></spml>"
    doc = parse_xml(text, "<t>", "spml")
    assert "SW204" in codes(doc)
    assert not any(d.code == "SW200" for d in doc.diagnostics)


def test_depth_limit_is_a_parameter() -> None:
    text = "<spml>\n<entry>\n  <term>M518x529S14c20481x471</term></entry></spml>"
    doc = parse_xml(text, "<t>", "spml", max_depth=2)
    assert codes(doc) == ["SW204"]
    assert (doc.diagnostics[0].span.line, doc.diagnostics[0].span.column) == (3, 3)
    assert codes(parse_xml(text, "<t>", "spml", max_depth=3)) == []


def test_size_limit() -> None:
    text = read(EXAMPLES / "hello.spml")
    doc = parse_xml(text, "<t>", "spml", max_chars=100)
    assert codes(doc) == ["SW004"] and doc.entries == ()
    assert codes(parse_xml(text, "<t>", "spml", max_chars=len(text))) == []


@pytest.mark.parametrize("text", ["", "  \n", "\ufeff"])
def test_empty(text: str) -> None:
    for fmt in XML_FORMATS:
        assert codes(parse_xml(text, "<t>", fmt)) == ["SW003"]


def test_not_well_formed_gives_line_and_column() -> None:
    text = ('<?xml version="1.0"?>\n<swml dialect="S">\n  <sign>\n'
            '  <symbol x="1" y="2">S14c20</sign>\n</swml>\n')
    doc = parse_xml(text, "<t>", "swml-s")
    assert codes(doc) == ["SW200"]
    span = doc.diagnostics[0].span
    assert (span.line, span.column) == (4, 36)
    assert "mismatch" in doc.diagnostics[0].message
    assert "nothing from line 3 on" in doc.diagnostics[0].message


def test_truncated_spml_keeps_earlier_entries() -> None:
    text = read(CASES / "truncated.spml")
    doc = parse_xml(text, "<t>", "spml")
    assert [e.id for e in doc.entries] == ["1", "2"]
    assert [e.glosses for e in doc.entries] == [("first",), ("second",)]
    (problem,) = doc.diagnostics
    assert problem.code == "SW200" and problem.entry is None
    assert "nothing from line 11 on could be read" in problem.message


@pytest.mark.parametrize("fraction", [0.05, 0.2, 0.4, 0.6, 0.8, 0.95, 0.99])
def test_truncated_anywhere_keeps_complete_entries(fraction: float) -> None:
    text = read(CASES / "dictionary.spml")
    cut = int(len(text) * fraction)
    whole = parse_xml(text, "<t>", "spml")
    doc = parse_xml(text[:cut], "<t>", "spml")
    check_invariants(doc, text[:cut])
    assert "SW200" in codes(doc)
    complete = [e for e in whole.entries if e.span.end <= cut]
    assert doc.entries == tuple(complete)


def test_big_spml_streams_and_survives_a_late_error() -> None:
    entry = '<entry id="{0}"><term>M518x529S14c20481x471</term><term>w{0}</term></entry>\n'
    body = "".join(entry.format(i) for i in range(20000))
    text = f"<spml>\n{body}<entry id='bad'><term>M5</entry></spml>"
    doc = parse_xml(text, "<t>", "spml")
    assert len(doc.entries) == 20000
    assert codes(doc) == ["SW200"]
    assert doc.diagnostics[0].span.line == 20002


@pytest.mark.parametrize("fmt, text, hint", [
    ("spml", "<swml dialect='S'/>", "swml-s"),
    ("swml-s", '<swml version="1.0-d2"><sw_text/></swml>', "swml"),
    ("swml", '<swml dialect="S"/>', "swml-s"),
    ("sbml", "<spml/>", "spml"),
    ("ksw", "<spml/>", "spml"),
    ("spml", "<html><body/></html>", "<spml>"),
])
def test_wrong_root(fmt: str, text: str, hint: str) -> None:
    doc = parse_xml(text, "<t>", fmt)
    assert codes(doc) == ["SW201"]
    assert hint in (doc.diagnostics[0].hint or "")
    assert doc.entries == ()


def test_dtd_problem_belongs_to_its_entry() -> None:
    doc = parse(read(CASES / "not-by-dtd.spml"))
    assert [e.items != () for e in doc.entries] == [True, True, True]
    by_entry = {}
    for d in doc.diagnostics:
        by_entry.setdefault(d.entry, []).append((d.code, d.span.line))
    assert by_entry == {2: [("SW202", 6), ("SW202", 6), ("SW202", 8)],
                        None: [("SW202", 2), ("SW202", 13)]}


def test_fsw_diagnostics_point_into_the_term() -> None:
    text = ("<spml>\n <entry id='1'>\n"
            "  <term><![CDATA[  M518x529S14c20481x471S2710Z503x489]]></term>\n </entry>\n</spml>")
    doc = parse_xml(text, "<t>", "spml")
    (problem,) = doc.diagnostics
    assert problem.code == "SW100" and problem.entry == 1
    assert text[problem.span.start:problem.span.start + 6] == "S2710Z"
    line = text.split("\n")[problem.span.line - 1]
    assert line[problem.span.column - 1:].startswith("S2710Z")


def test_sign_spans_in_cdata_and_plain_terms() -> None:
    text = read(CASES / "dictionary.spml")
    doc = parse_xml(text, "<t>", "spml")
    for entry in doc.entries:
        assert text[entry.span.start:].startswith("<entry")
        assert text[:entry.span.end].endswith("</entry>")
        for item in entry.items:
            composed = fsw.compose_item(item)
            assert text[item.span.start:item.span.end] == composed


def test_coordinates_checked() -> None:
    text = ('<swml dialect="S">\n<sign>\n<symbol x="12.5" y="0">S14c20</symbol>\n'
            '<symbol x="-200" y="0">S14c20</symbol>\n</sign>\n</swml>')
    doc = parse_xml(text, "<t>", "swml-s")
    assert [(d.code, d.span.line) for d in doc.diagnostics] == [("SW208", 3), ("SW102", 4)]
    assert doc.entries[0].items == ()
    assert text[doc.diagnostics[0].span.start:doc.diagnostics[0].span.end] == "12.5"


def test_invalid_keys() -> None:
    text = ('<signbox>\n<sym left="0" top="0">S1ffff</sym>\n<sym left="0" top="0">hand</sym>\n'
            '<sym left="0" top="0">01-05-001</sym>\n</signbox>')
    doc = parse_xml(text, "<t>", "ksw")
    assert [(d.code, d.span.line) for d in doc.diagnostics] == [
        ("SW101", 2), ("SW101", 3), ("SW206", 4)]
    assert doc.entries[0].items == ()


def test_sss_1995_is_one_error_and_entries_are_kept() -> None:
    doc = parse(read(CASES / "sss-1995.swml.xml"))
    (problem,) = [d for d in doc.diagnostics if d.is_error]
    assert problem.code == "SW207" and problem.entry is None
    assert "SSS-1995" in problem.message
    assert [(e.glosses, e.items) for e in doc.entries] == [(("one",), ()), (("two",), ())]
    notes = [(d.code, d.severity.value, d.entry) for d in doc.diagnostics if not d.is_error]
    assert notes == [("SW207", "note", 1), ("SW207", "note", 2)]


def test_swml_without_symbolset_is_sss_1995() -> None:
    doc = parse_xml('<swml version="1.0-d2"><sw_text><sign_box/><new_line/><sign_box/></sw_text>'
                    "</swml>", "<t>", "swml")
    assert codes(doc) == ["SW207", "SW207", "SW207"] and len(doc.entries) == 2
    assert [d.entry for d in doc.diagnostics] == [1, 2, None]


def test_ksw_fragment_errors_on_the_root_line_point_at_the_text() -> None:
    text = "<signbox><sym left='1' top='2'>S14c20</sym></signbox><punc>S38800</pun>"
    doc = parse_xml(text, "<t>", "ksw")
    assert codes(doc) == ["SW200"]
    span = doc.diagnostics[0].span
    assert span.line == 1 and text[span.start - len("</pun>"):span.start] == "</pun>"
    assert len(doc.entries) == 1 and len(doc.entries[0].items) == 1


def test_lone_surrogate_is_reported() -> None:
    doc = parse_xml("<spml><entry><term>\ud800</term></entry></spml>", "<t>", "spml")
    assert codes(doc) == ["SW002"]


def test_comments_and_processing_instructions_do_not_shift_spans() -> None:
    text = ("<spml><!-- <entry> --><?pi <entry>?>\n<entry id='1'><!-- c --><term><![CDATA[x]]>"
            "</term><term>M518x529S14c20481x471</term></entry></spml>")
    doc = parse_xml(text, "<t>", "spml")
    assert doc.diagnostics == ()
    (entry,) = doc.entries
    assert entry.glosses == ("x",)
    sign = entry.items[0]
    assert text[sign.span.start:sign.span.end] == "M518x529S14c20481x471"
    assert text[entry.span.start:entry.span.start + 6] == "<entry"


# --- fuzzing: no input ever raises ---

SEEDS = [read(p) for p in FIXTURES] + [read(p) for p in sorted(EXAMPLES.glob("hello.*"))]
NAMES = ["spml", "entry", "term", "text", "src", "swml", "sbml", "sign", "gloss", "symbol",
         "signbox", "seq", "sym", "punc", "ksw", "sw_table", "sw_text", "table_entry",
         "sign_box", "shape", "transformation", "new_line", "table_length", "x"]
ATTRS = ["id", "x", "y", "lane", "dialect", "left", "top", "max_x", "max_y", "number",
         "variation", "fill", "rotation", "flop", "symbolset", "version", "gloss"]
VALUES = st.one_of(st.integers(-1000, 1000).map(str), st.sampled_from(
    ["S", "s", "ISWA-2010", "0", "-1", "1", "Left", "01-05-001-01", "x", "", "1.0-d2"]),
    st.text(max_size=5))
TEXTS = st.one_of(st.sampled_from([HELLO, "S14c20", "01-05-001-01-03-01", "S38800",
                                   "<![CDATA[M518x529]]>", "&amp;", "&lt;", "&#65;", ""]),
                  st.text(max_size=10))


def _element(children):
    return st.builds(
        lambda name, attrs, kids, text: (
            f"<{name}" + "".join(f' {k}="{v}"' for k, v in attrs.items()) + ">" + text
            + "".join(kids) + f"</{name}>"),
        st.sampled_from(NAMES), st.dictionaries(st.sampled_from(ATTRS), VALUES, max_size=3)
        .map(lambda d: {k: v.replace('"', "").replace("<", "").replace("&", "") for k, v in
                        d.items()}),
        st.lists(children, max_size=4), TEXTS)


XMLISH = st.recursive(TEXTS, _element, max_leaves=25)


@st.composite
def mutated(draw) -> str:
    text = draw(st.sampled_from(SEEDS))
    for _ in range(draw(st.integers(1, 6))):
        at = draw(st.integers(0, len(text)))
        how = draw(st.sampled_from(["cut", "delete", "insert", "replace"]))
        piece = draw(st.sampled_from(["<", ">", "&", "]]>", "<!--", "-->", '"', "'", "\n",
                                      "</entry>", "<entry>", "<sign>", "<![CDATA[", "\x00",
                                      "\r", "\ud800", "<!DOCTYPE x [", "S1", "-", "9"])
                     | st.text(max_size=4))
        if how == "cut":
            text = text[:at]
        elif how == "delete":
            text = text[:at] + text[at + draw(st.integers(1, 20)):]
        elif how == "insert":
            text = text[:at] + piece + text[at:]
        else:
            text = text[:at] + piece + text[at + len(piece):]
    return text


FUZZ = settings(max_examples=400, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@FUZZ
@given(st.one_of(st.text(), st.binary().map(lambda b: b.decode("latin-1")), mutated(),
                 XMLISH), st.sampled_from(XML_FORMATS))
def test_fuzz_never_raises(text: str, fmt: str) -> None:
    doc = parse_xml(text, "<fuzz>", fmt)
    check_invariants(doc, text)


@FUZZ
@given(st.one_of(mutated(), XMLISH))
def test_fuzz_through_detection(text: str) -> None:
    fmt = detect_format(text)
    assume(fmt in XML_FORMATS)
    check_invariants(parse(text, name="<fuzz>"), text)


# --- the real dictionary ---

def test_dev_dictionary() -> None:
    text = shared_file(DEV_DICTIONARY).read_text(encoding="utf-8")
    doc = parse(text, name=DEV_DICTIONARY.name)
    assert doc.format == "spml"
    assert len(doc.entries) == 10708
    assert sum(1 for e in doc.entries if e.signs) == 10477
    counts: dict[str, int] = {}
    for d in doc.diagnostics:
        counts[d.code] = counts.get(d.code, 0) + 1
    assert counts == {"SW205": 230, "SW103": 1}
    for entry in doc.entries[:500]:
        for sign in entry.signs:
            assert text[sign.span.start:sign.span.end] == fsw.compose_sign(sign)


# --- details of the conventions ---

def test_refused_documents_are_still_detected() -> None:
    assert detect_xml_format(BILLION_LAUGHS) == "spml"
    assert codes(parse(BILLION_LAUGHS)) == ["SW203"]


def test_huge_text_node_is_refused_by_the_parser_limit() -> None:
    text = "<spml><png>" + "A" * 10_000_001 + "</png></spml>"
    assert codes(parse_xml(text, "<t>", "spml")) == ["SW200"]


def test_signpuddle_double_lane_bug_is_not_well_formed() -> None:
    text = '<signbox lane="Left" lane="right"><sym left="0" top="0">S14c20</sym></signbox>'
    assert codes(parse_xml(text, "<t>", "ksw")) == ["SW200"]


def test_ksw_seq_forms_and_centred_punctuation() -> None:
    text = ("<ksw><signbox><seq>S14c20 01-05-001-01-03-01</seq><seq>S00000S27106</seq></signbox>"
            "<punc>S38800</punc></ksw>")
    doc = parse_xml(text, "<t>", "ksw")
    assert doc.diagnostics == ()
    sign, punctuation = doc.entries[0].items
    assert sign.prefix_keys == "S14c20S14c20S00000S27106"
    assert (sign.box, sign.max_x, sign.max_y) == ("M", 500, 500)
    assert [text[s.span.start:s.span.end] for s in sign.sequence] == [
        "S14c20", "01-05-001-01-03-01", "S00000", "S27106"]
    assert fsw.compose_item(punctuation) == "S38800464x496"


def test_swml_s_symbols_may_be_keys_or_swu() -> None:
    text = ('<swml dialect="S"><sign><symbol x="106" y="96">S14c20</symbol>'
            '<symbol x="128" y="114">\U00040001</symbol></sign></swml>')
    sign = parse_xml(text, "<t>", "swml-s").entries[0].items[0]
    assert [s.key for s in sign.symbols] == ["S14c20", "S10000"]


def test_swml_3_part_number_with_variation() -> None:
    text = ('<swml version="1.0-d2" symbolset="iswa 2010"><sw_text><sign_box><symbol x="481" '
            'y="471"><shape number="01-05-001" variation="01" fill="3"/><transformation '
            'rotation="8" flop="1"/></symbol></sign_box></sw_text></swml>')
    doc = parse_xml(text, "<t>", "swml")
    assert doc.diagnostics == ()
    assert doc.entries[0].items[0].symbols[0].key == "S14c2f"


def test_swu_character_outside_iswa_is_reported() -> None:
    """Found by the fuzzer: an SWU character of the symbol range that is no ISWA 2010 symbol."""
    doc = parse("<punc>\U0004b911</punc>")
    assert "SW101" in codes(doc)


@pytest.mark.parametrize("path", FIXTURES, ids=lambda p: p.name)
def test_a_reading_in_steps_gives_the_document_and_each_entry_with_its_diagnostics(
        path: pathlib.Path, monkeypatch) -> None:
    """Read a chunk of 97 characters at a time (so every fixture takes many steps), the steps
    hold the document's entries and diagnostics, each entry's diagnostics no later than the
    entry itself (a batch compiles an entry as soon as it comes), and the last step has the
    document that parse() gives."""
    from slcompile.syntax import parse_in_steps, xmlsafe

    text = read(path)
    whole = parse(text, name=path.name)
    monkeypatch.setattr(xmlsafe, "CHUNK", 97)
    steps = list(parse_in_steps(text, name=path.name))
    assert steps[-1].document == whole
    assert all(step.document is None for step in steps[:-1])
    assert {step.format for step in steps} == {whole.format}
    assert tuple(e for step in steps for e in step.entries) == whole.entries
    found = [d for step in steps for d in step.diagnostics]
    assert sorted(found, key=repr) == sorted(whole.diagnostics, key=repr)
    came = {e.number: k for k, step in enumerate(steps) for e in step.entries}
    for k, step in enumerate(steps):
        for diagnostic in step.diagnostics:
            if diagnostic.entry is not None and diagnostic.entry in came:
                assert k <= came[diagnostic.entry], (diagnostic, k)
    if len(whole.entries) > 1 and whole.format != "ksw":  # KSW's one entry ends with it
        assert len(steps) > 1
