"""Stage 3, resolve: plans from readings and from the keyframe lexicon."""

from __future__ import annotations

import numpy as np
import pytest

from slcompile.lexicon.vocabulary import LexiconDataError
from slcompile.pipeline import check
from slcompile.resolve import compose, load_keyframes, resolve
from slcompile.resolve.keyframes import COLUMNS, read_keyframes
from slcompile.resolve.paths import arrow_frame
from slcompile.syntax import parse

HELLO = "AS14c20S27106M518x529S14c20481x471S27106503x489"


def plan_of(fsw: str, gloss: str | None = None):
    document = parse(fsw, fmt="fsw")
    reading = check(document).readings[(1, 0)]
    return resolve(document.entries[0].items[0], reading, name="x", gloss=gloss)


def test_hello_is_a_hold_a_repeated_stroke_and_a_hold():
    plan = plan_of(HELLO)
    assert [p.kind for p in plan.phases] == ["hold", "move", "hold"]
    assert plan.hands == ("right",) and plan.origin == "composed"
    start = plan.phases[0].hand("right").key
    assert start.site == "neutral" and start.palm == (0.0, 0.0, 1.0)
    stroke = plan.phases[1].hand("right").stroke
    path = np.array(stroke.path)
    assert stroke.repetition == 3 and not stroke.closed
    assert path[-1][0] < -0.1 and abs(path[-1][1]) < 1e-9, "to the signer's right, level"
    assert plan.phases[1].hand("right").symbols == (1,)


def test_arrow_frames_follow_the_readme_table():
    u, v, w = arrow_frame("wall", 0.0, False)
    assert np.allclose(v, (0, 1, 0)) and np.allclose(u, (-1, 0, 0)) and np.allclose(w, (0, 0, 1))
    u, v, w = arrow_frame("floor", 90.0, False)
    assert np.allclose(v, (1, 0, 0)) and np.allclose(u, (0, 0, 1))
    assert np.allclose(arrow_frame("wall", 0.0, True)[0], (1, 0, 0)), "mirrored flips u"


def test_contacts_become_a_touching_point_at_the_site():
    thank_you = "AS15a00S26500S2ff00M535x535S26500521x497S2ff00482x482S15a00495x508"
    plan = plan_of(thank_you)
    keys = [p.hand("right").key for p in plan.phases]
    assert any(k.contact is None for k in keys)
    deaf = plan_of("AS10011S20500S2ff00M539x529S20500502x518S10011518x499S2ff00482x483")
    touching = [p.hand("right").key for p in deaf.phases if p.hand("right").key.contact]
    assert touching and touching[0].offset == (0.0, 0.0, 0.0)
    assert touching[0].point.endswith("_tip") or touching[0].point in ("palm", "knuckles")


def test_face_symbols_become_poses_of_their_phase():
    who = "AS1e110S21800S30300S30a00S34600M518x532S1e110464x506S34600482x488S30300482x477" \
          "S21800458x491S30a00482x488"
    plan = plan_of(who)
    faces = [pose for phase in plan.phases for pose in phase.face]
    assert {pose.articulator for pose in faces} >= {"brows"}
    assert all(pose.symbols for pose in faces)


def test_a_gloss_of_the_keyframe_lexicon_wins_and_keeps_the_source():
    plan = plan_of(HELLO, gloss="Bye")
    assert plan.origin == "keyframes" and plan.source == HELLO and plan.gloss == "Bye"
    assert plan.phases[1].hand("right").stroke.fingers
    assert len(load_keyframes()) >= 2


def test_a_keyframe_sign_realises_the_written_steps_in_order():
    # BYE's hand-made hold and wave stand for HELLO's written hand (0) and arrow (1), so the
    # segments say which written symbol each phase shows (and a judge can hold them to it)
    plan = plan_of(HELLO, gloss="Bye")
    assert [phase.hand("right").symbols for phase in plan.phases] == [(0,), (1,)]
    # a reading whose steps do not pair with the phases: no written symbol is claimed
    lone = "M518x518S14c20482x483"
    assert all(not phase.hand("right").symbols for phase in plan_of(lone, gloss="Bye").phases)


def test_the_keyframe_reader_names_the_bad_cell(tmp_path):
    good = "\t".join(["s", "gloss:s", "1", "right", "neutral", "0,0,0", "0,0,1", "0,1,0", "S14c",
                      "palm", "-", "1", "chosen"])
    header = "\t".join(COLUMNS)
    path = tmp_path / "k.tsv"
    path.write_text(f"{header}\n{good}\n", encoding="utf-8")
    assert read_keyframes(path).find("x", "S") is not None
    for column, bad in (("site", "elbowpit"), ("handshape", "S999"), ("palm", "0,0,0"),
                        ("stroke", "wiggle=3"), ("source", " ")):
        cells = good.split("\t")
        cells[COLUMNS.index(column)] = bad
        path.write_text(header + "\n" + "\t".join(cells) + "\n", encoding="utf-8")
        with pytest.raises(LexiconDataError, match=r"k\.tsv:2:"):
            read_keyframes(path, label="k.tsv")


def test_compose_needs_no_lexicon_match():
    document = parse(HELLO, fmt="fsw")
    reading = check(document).readings[(1, 0)]
    assert compose(document.entries[0].items[0], reading, name="x").origin == "composed"
