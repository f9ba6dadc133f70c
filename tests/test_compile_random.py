"""Any sign the ISWA 2010 table can write compiles or is reported: random sign boxes (1 to 7
symbols of every kind, the hands most often, anywhere near the middle of the box), as single
signs and as texts.  None raises; every sign is a clip or has an error diagnostic; every clip
is within the joint limits, no joint turns faster than the limit, every key is finite and a
unit quaternion (a hand may still pass through the torso: random symbols ask for what no
signer would, so that check is left to the dictionary's conformance); the file passes the
Khronos validator and three.js plays every clip."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gltf_tools import read_glb, three_check, validate
from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance import judge
from slcompile.ir.sign import Sign
from slcompile.ir.symbols import iswa2010
from slcompile.pipeline import CompileOptions
from slcompile.syntax import parse

TABLE = iswa2010()
KEYS_BY_KIND: dict[str, list[str]] = {}
for _key in sorted(TABLE.sizes):
    KEYS_BY_KIND.setdefault(TABLE.base(_key).kind, []).append(_key)
KINDS = ["hand"] * 4 + sorted(KEYS_BY_KIND)  # a hand in about half the symbols
MAN = choose_avatar("man")


def random_sign(draw_index, draw_place) -> str:
    """An FSW sign box of 1-7 symbols; ``draw_index(n)`` picks in range(n), ``draw_place()``
    a coordinate."""
    symbols = []
    for _ in range(1 + draw_index(7)):
        keys = KEYS_BY_KIND[KINDS[draw_index(len(KINDS))]]
        symbols.append((keys[draw_index(len(keys))], draw_place(), draw_place()))
    right = max(x + TABLE.size(key)[0] for key, x, _ in symbols)
    bottom = max(y + TABLE.size(key)[1] for key, _, y in symbols)
    return f"M{min(right, 999)}x{min(bottom, 999)}" + "".join(
        f"{key}{x}x{y}" for key, x, y in symbols)


def compiled(text: str):
    document = parse(text, fmt="fsw")
    output = compile_to_gltf([document], avatar=MAN, mesh=False, options=CompileOptions())
    signs = sum(1 for entry in document.entries for item in entry.items
                if isinstance(item, Sign))
    return document, output, signs


def animation_names(glb: bytes) -> list[str]:
    return [a["name"] for a in read_glb(glb)[0]["animations"]]


def accounted_for(output, signs: int) -> bool:
    """Every sign is a clip or is named as failed, with an error diagnostic for each."""
    clips = [n for n in animation_names(output.gltf.glb()) if n != "sentence"] \
        if output.clips else []
    errors = [d for d in output.diagnostics if d.is_error]
    return len(clips) + len(output.failed) == signs and len(errors) >= len(output.failed)


def plausible_but_for_the_torso(glb: bytes) -> list[str]:
    """The plausibility problems of the file's clips, but for hands in the torso."""
    plausibility = judge(glb, only=["plausibility"], examples=50).rules["plausibility"]
    found = []
    for failure in plausibility.failures:
        found += [f"{failure.animation}: {problem}" for problem in failure.measured.split("; ")
                  if not problem.startswith("torso:")]
    return found


@pytest.fixture(scope="module")
def random_file(tmp_path_factory):
    rng = random.Random(2026)
    lines = []
    while len(lines) < 120:
        signs = [random_sign(rng.randrange, lambda: rng.randint(430, 560))
                 for _ in range(rng.choice([1, 1, 1, 3]))]
        lines.append(" ".join(signs))
    document, output, signs = compiled("\n".join(lines))
    path = tmp_path_factory.mktemp("random") / "random.glb"
    path.write_bytes(output.gltf.glb())
    return document, output, signs, path


def test_random_signs_are_compiled_or_reported(random_file):
    _, output, signs, _ = random_file
    assert accounted_for(output, signs)
    assert output.clips > 0.3 * signs  # not everything reported away


def test_random_signs_are_plausible(random_file):
    *_, path = random_file
    assert plausible_but_for_the_torso(path.read_bytes()) == []


def test_random_signs_pass_the_validator_and_play_in_three_js(random_file):
    *_, output, _, path = random_file
    (report,) = validate(path)
    assert report["numErrors"] == 0 and report["numWarnings"] == 0, report["messages"]
    assert [a["name"] for a in three_check(path)["animations"]] == animation_names(
        path.read_bytes())


@settings(max_examples=40)
@given(st.lists(st.tuples(st.integers(0, 10**9), st.integers(250, 750)), min_size=1,
                max_size=4), st.booleans())
def test_any_written_signs_compile_or_are_reported(seeds, as_text):
    signs = []
    for seed, middle in seeds:
        rng = random.Random(seed)
        signs.append(random_sign(rng.randrange,
                                 lambda: max(250, min(749, middle + rng.randint(-60, 60)))))
    _, output, count = compiled((" " if as_text else "\n").join(signs))
    assert accounted_for(output, count)
    if output.clips:
        assert plausible_but_for_the_torso(output.gltf.glb()) == []


FOUND = {
    "a shrug composed onto the arm's clavicle": [
        "M518x556S37d1d430x446S37c18437x525S2fe02458x541S28a29458x510S37e42448x504S1d81e489x444"
        "S36e05431x458"],
    "a transition between signs across the shoulder's gimbal lock": [
        "M583x565S18917529x477S37e41548x483S35e01539x530S36600448x526S2ec29553x480"
        "S19702499x455", "M545x597S32434538x510S17b21458x441S2fc02442x545S30808490x553"],
    "a key half a degree from the lock, clamped by its own triple": [
        "M561x566S30336471x518S16c16540x533S32116477x531S37a1f474x531S3703d486x482",
        "M594x552S1332a515x530S2372a470x460S37005542x493S18a4d500x476S18554512x449"
        "S2fe01555x497S19632503x502"],
    "two signs' head tilts added up": [
        "M535x542S35000499x430S2f807503x431S1072f480x477S16319478x516S3092a435x442",
        "M572x559S3091a527x509S16217481x533"],
    "a slerp passing near the shoulder's lock between two checked middles": [
        "M582x565S32113494x467S37023528x550S14930445x464S3791f469x527S1e822507x498"],
    "a transition whose densified way is longer than its turn (1,531 degrees/s)": [
        "M525x559S17711498x491S3712a461x504S37008465x497S2fa00514x552S1f517431x468"
        "S1fc2f496x433S1bc0c435x494",
        "M597x549S37600525x477S37c10461x441S1284d501x526S36f0f544x496S32704555x485"
        "S22231460x527S18b32507x498"],
}
"""Random signs that once left the limits or turned a joint too fast, each a text (its signs
and, for several, their sentence), with what did it."""


@pytest.mark.parametrize("signs", FOUND.values(), ids=FOUND.keys())
def test_signs_that_once_were_implausible_are_plausible(signs):
    _, output, count = compiled(" ".join(signs))
    assert accounted_for(output, count) and output.clips == count + (count > 1)
    assert plausible_but_for_the_torso(output.gltf.glb()) == []


LEFT_THE_LIMITS = {
    # on the Woman at 60 fps, the right shoulder's transition across x = -90 (zxy) had a
    # step ending 9 and 6.4 degrees from the lock whose slerp passed nearer between them and
    # left the box by 0.9 degrees in a spike the step's sixteenths missed
    "a step whose slerp dips nearer the lock than its ends": (
        "M557x579S14b05532x483S37017474x536S1eb02464x443S13955514x543S13d09457x485"
        "S37540465x531S15249499x468", "woman", CompileOptions(fps=60.0)),
    # on the Woman at double speed, a step of the right shoulder's first transition crosses
    # x = -90 on its Euler way while the slerp between its ends keeps away from the lock and
    # leaves the box by up to 23 degrees: the step is checked along its length all the same
    "a step whose Euler way crosses the lock": (
        "M541x552S30402487x509S16737521x440", "woman", CompileOptions(speed=2.0)),
    # on the Boy at double speed, a shoulder shrug composed onto the left clavicle's keys left
    # two neighbouring keys on the edge of its z range (-5 degrees) with x and y turning 26
    # degrees between them: the slerp between them dipped to -5.55 (keys are put between)
    "a shrug composed onto keys on the edge of a range": (
        "M572x579S36f2c507x474S17832509x532S37716529x430S37117487x545S1f751541x531"
        "S25e11516x441S28318486x548", "boy", CompileOptions(speed=2.0)),
}
"""Random signs whose played slerps once left the joint limits: each sign, the avatar and
the options it did so with."""


@pytest.mark.parametrize("sign, avatar, options", LEFT_THE_LIMITS.values(),
                         ids=LEFT_THE_LIMITS.keys())
def test_slerps_that_once_left_the_limits_stay_within_them(sign, avatar, options):
    output = compile_to_gltf([parse(sign, fmt="fsw")], avatar=choose_avatar(avatar),
                             mesh=False, options=options)
    assert plausible_but_for_the_torso(output.gltf.glb()) == []
