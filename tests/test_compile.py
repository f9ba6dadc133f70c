"""``slcompile compile`` and ``fingerspell``: from text to a valid, playable, deterministic
glTF; what a signer would see of HELLO, measured in three.js; sentences, timing, keyframes."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from gltf_tools import positions, read_glb, three_check, validate
from slcompile.compiler import choose_avatar, compile_to_gltf, fingerspelling
from slcompile.pipeline import CompileOptions, compile_documents
from slcompile.conformance import judge
from slcompile.solve import sentence
from slcompile.solve.body import BodyModel
from slcompile.syntax import parse

HELLO = "AS14c20S27106M518x529S14c20481x471S27106503x489"
THANK_YOU = "AS15a00S26500S2ff00M535x535S26500521x497S2ff00482x482S15a00495x508"
YES = "AS20320S23004M513x518S20320493x481S23004488x500"
MAN = choose_avatar("man")


def compile_text(text: str, **options):
    return compile_documents([parse(text, fmt="fsw")], BodyModel(MAN.skeleton),
                             CompileOptions(**options))


def run(*args: str, stdin: bytes | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "slcompile", *args], capture_output=True,
                          input=stdin, timeout=120)


@pytest.fixture(scope="module")
def hello_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hello")
    mesh, bare = folder / "hello.glb", folder / "hello-bare.gltf"
    for path, extra in ((mesh, []), (bare, ["--no-mesh"])):
        done = run("compile", "--fsw", HELLO, "-o", str(path), *extra)
        assert done.returncode == 0, done.stderr.decode()
    return mesh, bare


def test_outputs_pass_the_validator_and_play_in_three_js(hello_files):
    for report in validate(*hello_files):
        assert report["numErrors"] == 0 and report["numWarnings"] == 0, report["messages"]
    played = three_check(hello_files[0])
    assert [a["name"] for a in played["animations"]] == ["sign-1"]
    assert played["skinnedMeshes"], "the default avatar's mesh is in the file"
    assert not three_check(hello_files[1])["skinnedMeshes"]


def test_extras_follow_the_output_contract(hello_files):
    document, _ = read_glb(hello_files[0].read_bytes())
    (animation,) = document["animations"]
    extras = animation["extras"]
    assert extras["source"] == HELLO and isinstance(extras["clamped"], int)
    kinds = [s["kind"] for s in extras["segments"]]
    assert kinds[0] == kinds[-1] == "transition" and "move" in kinds and "hold" in kinds
    move = next(s for s in extras["segments"] if s["kind"] == "move")
    assert move["symbols"] == [1] and move["hands"] == {"right": [1]}
    starts = [s["t0"] for s in extras["segments"]]
    assert starts == sorted(starts)
    assert all(s["interpolation"] == "LINEAR" for s in animation["samplers"])


def test_hello_is_what_a_signer_sees(hello_files):
    """A spread right hand, palm out, fingers up, in front of the body, moving to the
    signer's right (the avatar's -X), measured on the file as three.js plays it."""
    document, _ = read_glb(hello_files[0].read_bytes())
    segments = document["animations"][0]["extras"]["segments"]
    hold = next(s for s in segments if s["kind"] == "hold")
    move = next(s for s in segments if s["kind"] == "move")
    at = (hold["t0"] + hold["t1"]) / 2
    joints = ["r_wrist", "r_middle1", "r_index1", "r_pinky1", "r_index_tip", "r_shoulder",
              "vt6"]
    played = three_check(hello_files[0], clip="sign-1",
                         times=[at, move["t0"], (move["t0"] + move["t1"]) / 2], nodes=joints)
    still, start, middle = (positions(s) for s in played["samples"])
    finger = still["r_middle1"] - still["r_wrist"]
    finger /= np.linalg.norm(finger)
    palm = np.cross(still["r_index1"] - still["r_pinky1"], finger)
    palm /= np.linalg.norm(palm)
    assert finger[1] > 0.8, f"fingers up: {finger}"
    assert palm[2] > 0.7, f"palm away from the signer: {palm}"
    assert still["r_wrist"][2] > still["vt6"][2] + 0.2, "in front of the body"
    spread = np.linalg.norm(still["r_index_tip"] - still["r_index1"])
    assert spread > 0.06, "the index finger is extended"
    travel = middle["r_middle1"] - start["r_middle1"]
    assert travel[0] < -0.03 and abs(travel[0]) > abs(travel[1]), f"to the right: {travel}"


def test_the_same_input_gives_the_same_bytes(tmp_path):
    first, second = tmp_path / "a.glb", tmp_path / "b.glb"
    for path in (first, second):
        assert run("compile", "examples/sentence.fsw", "-o", str(path)).returncode == 0
    assert first.read_bytes() == second.read_bytes()


def test_a_text_gets_a_sentence_without_rest_between_signs():
    compiled = compile_text(f"{HELLO} {THANK_YOU} {YES}")
    names = [c.name for c in compiled.clips]
    assert names == ["sign-1", "sign-2", "sign-3", "sentence"]
    sentence = compiled.clips[-1]
    signs = sentence.extras["signs"]
    assert [s["source"] for s in signs] == [HELLO, THANK_YOU, YES]
    between = [s for s in sentence.extras["segments"] if s["kind"] == "transition"
               and signs[0]["t1"] <= s["t0"] < signs[-1]["t0"]]
    assert len(between) == 2, "one transition from each sign to the next"
    keys = next(t for t in sentence.tracks if "r_shoulder" in getattr(t, "joints", ()))
    shoulder = keys.joints.index("r_shoulder")
    for transition in between:  # the arm stays raised: no return to rest
        inside = (keys.times_s >= transition["t0"]) & (keys.times_s <= transition["t1"])
        w = np.abs(keys.values[shoulder][inside][:, 0])
        assert np.all(2 * np.degrees(np.arccos(np.clip(w, 0, 1))) > 15)
    singles = sum(c.duration_s for c in compiled.clips[:-1])
    assert sentence.duration_s < singles, "shorter than the signs played from rest each"
    assert compile_text(f"{HELLO} {YES}", sentence=False).clips[-1].name == "sign-2"


def _rotation_at(clip, joint: str, times: np.ndarray) -> np.ndarray:
    """The one rotation track of ``joint`` in ``clip``, linearly sampled and renormalised."""
    tracks = [t for t in clip.tracks if t.path == "rotation" and joint in t.joints]
    assert len(tracks) == 1, f"{clip.name}: one rotation track for {joint}"
    keys = tracks[0]
    values = keys.values[keys.joints.index(joint)]
    out = np.stack([np.interp(times, keys.times_s, values[:, c]) for c in range(4)], axis=-1)
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def test_a_shrug_in_one_sign_and_an_arm_in_the_next_share_the_clavicle_track(tmp_path):
    # the first sign raises the left shoulder (S36e00, a face-track shrug of the clavicle);
    # the second reaches far with the left arm, which turns that same clavicle
    shrug = "M523x530S15d11486x492S26a03475x509S36e00477x470"
    reach = ("AS1dc10S20e00S2ea00S15d40S15d48S2d606S2d612S15d02S15d0aM585x544S1dc10415x504"
             "S2ea00441x486S20e00443x520S2d606563x470S2d612499x522S15d40551x491S15d48513x493"
             "S15d02531x455S15d0a529x525")
    first, second, sentence = compile_text(f"{shrug} {reach}").clips
    assert sentence.name == "sentence"
    signs = sentence.extras["signs"]
    inside = np.linspace(signs[0]["t0"], signs[0]["t1"], 9)  # the first sign plays unshifted
    shrugged = _rotation_at(first, "l_acromioclavicular", inside)
    assert np.degrees(2 * np.arccos(np.abs(shrugged[:, 0]).min())) > 5, "the shoulder rises"
    played = _rotation_at(sentence, "l_acromioclavicular", inside)
    np.testing.assert_allclose(np.abs(np.sum(played * shrugged, axis=-1)), 1.0, atol=1e-4)
    inner = [s for s in second.extras["segments"] if s["kind"] != "transition"]
    own = np.linspace(inner[0]["t0"], inner[-1]["t1"], 9)
    reached = _rotation_at(second, "l_acromioclavicular", own)
    assert np.degrees(2 * np.arccos(np.abs(reached[:, 0]).min())) > 1, "the clavicle turns"
    played = _rotation_at(sentence, "l_acromioclavicular", own + signs[1]["t0"] - own[0])
    np.testing.assert_allclose(np.abs(np.sum(played * reached, axis=-1)), 1.0, atol=1e-4)
    written = tmp_path / "shrug.glb"  # one track a joint: a file the validator passes
    written.write_bytes(compile_to_gltf([parse(f"{shrug} {reach}", fmt="fsw")], avatar=MAN,
                                        mesh=False).gltf.glb())
    (report,) = validate(written)
    assert report["numErrors"] == 0 and report["numWarnings"] == 0, report["messages"]
    assert [a["name"] for a in three_check(written)["animations"]] == [
        "sign-1", "sign-2", "sentence"]


def test_a_way_between_two_signs_of_a_text_goes_round_the_torso(monkeypatch, tmp_path):
    # dev dictionary: from the first sign's end the right hand goes down to touch the chest;
    # on the straight way there its fingertips went into the chest
    text = ("AS10012S20500S2d405S2ff00M552x553S10012506x510S2ff00482x483S20500494x504"
            "S2d405513x530 AS15a01S20500S30a00S33e00M518x557S15a01492x530S20500488x546"
            "S30a00482x482S33e00482x482")

    def torso_failures() -> list[str]:
        output = compile_to_gltf([parse(text, fmt="fsw")], avatar=MAN, mesh=False)
        found = judge(output.gltf.glb(), only=["plausibility"], examples=10)["plausibility"]
        return [f.measured for f in found.failures if "torso" in f.measured]

    assert torso_failures() == []
    # the sentence with its via is a file the validator passes and three.js plays
    written = tmp_path / "round.glb"
    written.write_bytes(compile_to_gltf([parse(text, fmt="fsw")], avatar=MAN,
                                        mesh=False).gltf.glb())
    (report,) = validate(written)
    assert report["numErrors"] == 0 and report["numWarnings"] == 0, report["messages"]
    assert [a["name"] for a in three_check(written)["animations"]] == [
        "sign-1", "sign-2", "sentence"]
    monkeypatch.setattr(sentence, "_round_the_torso", lambda body, joints, between, ends,
                        starts: [[end, start] for end, start in zip(ends, starts)])
    assert torso_failures() != []


def test_dictionaries_get_no_sentence():
    document = parse(open("examples/hello.spml", encoding="utf-8").read())
    compiled = compile_documents([document, document], BodyModel(MAN.skeleton))
    assert "sentence" not in [c.name for c in compiled.clips]
    assert len({c.name for c in compiled.clips}) == len(compiled.clips), "unique names"



def test_names_per_entry_and_the_unrealised_symbols_by_entry():
    """Signs are named uniquely among all the documents' signs, or as each entry alone would
    name them; the symbols the analysis does not realise come back by entry, as the
    analysis lists them (entries with none left out)."""
    from slcompile.analyse import analyse

    # the dev dictionary's "objectives": a contact written far from every hand (SW303)
    far = ("M543x568S10018463x480S10011481x464S2c300489x496S20500459x433S20500459x449"
           "S20500459x464S22c14457x526S22c04490x526S2c400503x496")
    document = parse(f"{HELLO}\n{far}\n{HELLO}", fmt="fsw")
    body = BodyModel(MAN.skeleton)
    unique = compile_documents([document], body, CompileOptions(sentence=False))
    alone = compile_documents([document], body, CompileOptions(sentence=False),
                              names_per_entry=True)
    assert [c.name for c in unique.clips] == ["sign-1", "sign-2", "sign-3"]
    assert [c.name for c in alone.clips] == ["sign-1"] * 3
    sign = document.entries[1].signs[0]
    expected = tuple(sign.symbols[i].key for i in analyse(sign, entry=2).unrealised)
    assert expected == ("S20500",)
    assert unique.unrealised == alone.unrealised == ({2: expected},)


def test_compile_entries_hands_out_what_compile_documents_makes_entry_by_entry(monkeypatch):
    """Entry by entry, in order, across parts (of two entries here): the clips, the
    diagnostics and the unrealised symbols that compiling the whole document gives (an entry
    that cannot be compiled with no clip)."""
    import slcompile.pipeline as pipeline
    from slcompile.emit.gltf import head
    from slcompile.emit.writer import GltfWriter
    from slcompile.pipeline import compile_entries

    monkeypatch.setattr(pipeline, "PART_ENTRIES", 2)
    far = ("M543x568S10018463x480S10011481x464S2c300489x496S20500459x433S20500459x449"
           "S20500459x464S22c14457x526S22c04490x526S2c400503x496")
    nothing = "AS37806M518x529S37806481x471"
    document = parse("\n".join([HELLO, far, nothing, YES, THANK_YOU]), fmt="fsw")
    body = BodyModel(MAN.skeleton)
    options = CompileOptions(sentence=False)
    staged = GltfWriter(*head(MAN.skeleton)).stager()  # comparable: bytes and text
    whole = compile_documents([document], body, options, prepare=staged, names_per_entry=True)
    entries = list(compile_entries(document, body, options, prepare=staged))
    assert [e.entry for e in entries] == list(document.entries)
    assert [len(e.clips) for e in entries] == [1, 1, 0, 1, 1]
    assert [c for e in entries for c in e.clips] == list(whole.clips)
    assert [d for e in entries for d in e.diagnostics] == \
        [d for d in whole.diagnostics if d.entry is not None]
    assert {e.entry.number: e.unrealised for e in entries if e.unrealised} == whole.unrealised[0]

def duration(clip) -> float:
    inner = [s for s in clip.extras["segments"] if s["kind"] != "transition"]
    return inner[-1]["t1"] - inner[0]["t0"]


def test_fast_is_shorter_and_slow_is_longer():
    plain = compile_text("AS14c20S22a00M518x529S14c20481x471S22a00503x489").clips[0]
    fast = compile_text("AS14c20S22a00S2f700M518x529S14c20481x471S22a00503x489"
                        "S2f700520x470").clips[0]
    slow = compile_text("AS14c20S22a00S2f800M518x529S14c20481x471S22a00503x489"
                        "S2f800520x470").clips[0]
    assert duration(fast) < duration(plain) < duration(slow)
    assert duration(compile_text(HELLO, speed=2.0).clips[0]) < duration(
        compile_text(HELLO).clips[0])


def test_a_gloss_in_the_keyframe_lexicon_uses_its_keyframes():
    document = parse(f"<spml><entry id='153'><term>{HELLO}</term><term>bye</term>"
                     "</entry></spml>")
    (clip,) = compile_documents([document], BodyModel(MAN.skeleton)).clips
    assert clip.name == "bye" and clip.extras["origin"] == "keyframes"
    hello = compile_text(HELLO).clips[0]
    assert "origin" not in hello.extras


def test_fingerspelling_sasl_and_the_movement_of_j_and_z(tmp_path):
    output = tmp_path / "sasl.glb"
    done = run("fingerspell", "SASL", "--alphabet", "sfs", "--no-mesh", "-o", str(output))
    assert done.returncode == 0, done.stderr.decode()
    document, _ = read_glb(output.read_bytes())
    assert [a["name"] for a in document["animations"]] == ["s", "a", "s-2", "l", "sentence"]
    assert validate(output)[0]["numErrors"] == 0
    jz = compile_to_gltf([fingerspelling("jz", "ase")], avatar=MAN, mesh=False)
    document, _ = read_glb(jz.gltf.glb())
    for animation in document["animations"][:2]:
        assert any(s["kind"] == "move" for s in animation["extras"]["segments"])


def test_bad_input_is_reported_and_the_rest_still_compiles(tmp_path):
    source = tmp_path / "mixed.fsw"
    source.write_text(f"{HELLO}\nAS14c20M518x529S14c2X481x471\n{YES}\n", encoding="utf-8")
    output = tmp_path / "mixed.glb"
    done = run("compile", str(source), "--no-mesh", "-o", str(output))
    assert done.returncode == 1 and b"Traceback" not in done.stderr
    assert b"error[" in done.stderr
    document, _ = read_glb(output.read_bytes())
    assert len([a for a in document["animations"] if a["name"] != "sentence"]) == 2


def test_cli_refusals_are_clear():
    unknown = run("compile", "--fsw", HELLO, "--avatar", "nobody", "-o", "x.glb")
    assert unknown.returncode == 1 and b"SW403" in unknown.stderr
    assert run("compile", "-o", "x.glb").returncode == 2
    wrong = run("compile", "--fsw", HELLO, "-o", "x.txt")
    assert wrong.returncode == 2 and b".glb or .gltf" in wrong.stderr
    assert run("fingerspell", "abc", "--alphabet", "zzz", "-o", "x.glb").returncode == 2


def test_stdin_to_stdout():
    done = run("compile", "-", "--no-mesh", "-o", "-", stdin=HELLO.encode())
    assert done.returncode == 0
    document, _ = read_glb(done.stdout)
    assert document["animations"][0]["extras"]["source"] == HELLO
    assert json.dumps(document)
