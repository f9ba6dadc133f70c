"""The clip-by-clip writer (slcompile.emit.writer): spooled to disk it writes the very bytes
that the in-memory document gives, for .glb and .gltf, with and without a mesh."""

from __future__ import annotations

import dataclasses
import io
import json
import pickle

import numpy as np
import pytest

from gltf_tools import accessor, read_glb
from slcompile.emit import writer as writer_module
from slcompile.emit.gltf import GltfOutput, emit_gltf, head
from slcompile.emit.mesh import bone_mesh
from slcompile.emit.writer import GltfWriter
from slcompile.ir.pose import Clip, ClipError, JointKeys, Track
from test_emit_gltf import CLIPS, SKELETON


def _spooled(clips, mesh=None, fmt="glb") -> bytes:
    document, blob, index = head(SKELETON, mesh=mesh)
    out = io.BytesIO()
    with GltfWriter(document, blob, index, spool=True) as writer:
        for clip in clips:
            writer.add(clip)
        written = writer.write(out, fmt)
    assert written == len(out.getvalue())
    return out.getvalue()


@pytest.mark.parametrize("with_mesh", [False, True])
@pytest.mark.parametrize("count", [0, 1, len(CLIPS)])
def test_spooled_bytes_equal_the_in_memory_file(with_mesh, count):
    mesh = bone_mesh(SKELETON) if with_mesh else None
    expected = emit_gltf(SKELETON, CLIPS[:count], mesh=mesh)
    assert _spooled(CLIPS[:count], mesh) == expected.glb()
    assert _spooled(CLIPS[:count], mesh, "gltf").decode() == expected.gltf()


def _keyed_clip() -> Clip:
    """Joint keys whose rows flip hemisphere (and start in either), beside a track of another
    length, under a name JSON must escape (and ``%``, which the staged text doubles)."""
    rng = np.random.default_rng(7)
    rotations = rng.normal(size=(3, 6, 4))
    rotations /= np.linalg.norm(rotations, axis=-1, keepdims=True)
    rotations[1, 0] *= -1
    return Clip('a "quoted" \\ näme at 100%d%%', (
        JointKeys(("r_shoulder", "r_elbow", "r_wrist"), np.linspace(0, 1, 6), rotations),
        Track("l_wrist", (0.0, 0.5), ((1.0, 0.0, 0.0, 0.0), (-1.0, 0.0, 0.0, 0.0))),
        JointKeys(("HumanoidRoot",), np.array([0.0, 2.0]), np.ones((1, 2, 3)),
                  path="translation"),
    ), {"source": "M1", "segments": [], "clamped": 0,
        "note": ["é %s", {"b": 1, "a": None}]})


@pytest.mark.parametrize("fmt", ["glb", "gltf"])
def test_joint_keys_spooled_give_the_in_memory_bytes(fmt):
    clips = [_keyed_clip(), *CLIPS]
    expected = emit_gltf(SKELETON, clips)
    assert _spooled(clips, fmt=fmt) == (expected.glb() if fmt == "glb"
                                        else expected.gltf().encode())


def test_each_row_of_joint_keys_keeps_its_first_key_and_then_one_hemisphere():
    clip = _keyed_clip()
    document, blob = read_glb(emit_gltf(SKELETON, [clip]).glb())
    (animation,) = document["animations"]
    assert animation["name"] == clip.name and animation["extras"]["note"][0] == "é %s"
    outputs = {(document["nodes"][c["target"]["node"]]["name"], c["target"]["path"]):
               accessor(document, blob, animation["samplers"][c["sampler"]]["output"])
               for c in animation["channels"]}
    rotations = clip.tracks[0].values
    for row, joint in enumerate(clip.tracks[0].joints):
        q_xyzw = outputs[(joint, "rotation")].astype(float)
        assert np.allclose(q_xyzw[0], rotations[row, 0, [1, 2, 3, 0]], atol=1e-6)
        assert np.all(np.sum(q_xyzw[1:] * q_xyzw[:-1], axis=1) >= 0)
        assert np.allclose(np.abs(np.sum(q_xyzw * rotations[row][:, [1, 2, 3, 0]], axis=1)), 1,
                           atol=1e-6)
    assert np.array_equal(outputs[("l_wrist", "rotation")], [[0, 0, 0, 1], [0, 0, 0, 1]])
    assert np.array_equal(outputs[("HumanoidRoot", "translation")], np.ones((2, 3)))


def test_arrays_are_shared_only_among_the_recent_ones(monkeypatch):
    again = dataclasses.replace(CLIPS[0], name="again")
    shared = emit_gltf(SKELETON, [CLIPS[0], again]).document
    alone = emit_gltf(SKELETON, [CLIPS[0]]).document
    assert len(shared["accessors"]) == len(alone["accessors"])  # the copy adds no arrays
    monkeypatch.setattr(writer_module, "RECENT_ARRAYS", 1)
    forgetful = emit_gltf(SKELETON, [CLIPS[0], again]).document
    assert len(forgetful["accessors"]) > len(shared["accessors"])
    assert all(s["output"] < len(forgetful["accessors"])
               for a in forgetful["animations"] for s in a["samplers"])


def test_a_refused_clip_leaves_nothing_behind():
    document, blob, index = head(SKELETON)
    writer = GltfWriter(document, blob, index)
    writer.add(CLIPS[0])
    before = writer.result()
    with pytest.raises(ClipError, match="used twice"):
        writer.add(CLIPS[0])
    after = writer.result()
    assert json.dumps(before[0]) == json.dumps(after[0]) and before[1:] == after[1:]


def test_members_serialised_before_give_the_same_text():
    document, _, _ = head(SKELETON)
    known = {key: (document[key], writer_module.json_text(document[key]))
             for key in ("nodes", "skins", "scenes")}
    odd = {**document, "asset": {"extras": {"gloss": '"nodes":"\u0001nodes"',
                                            "nodes": "\u0001nodes"}}}
    for value in (document, odd):
        assert writer_module.json_text_spliced(value, known) == writer_module.json_text(value)
    # a member that is not the very object serialised is serialised anew
    changed = {**document, "nodes": [dict(n, name="x") for n in document["nodes"]]}
    assert writer_module.json_text_spliced(changed, known) == \
        writer_module.json_text(changed)


def test_a_clip_staged_elsewhere_and_pickled_is_written_as_the_clip():
    """What a worker process sends back (the writer's stager's result, through pickle) adds
    the very bytes that adding the clip does, arrays shared with the clips before it."""
    clips = [_keyed_clip(), *CLIPS, dataclasses.replace(CLIPS[0], name="again")]
    document, blob, index = head(SKELETON)
    direct, staged = GltfWriter(document, blob, index), GltfWriter(document, blob, index)
    stager = pickle.loads(pickle.dumps(staged.stager()))
    for clip in clips:
        direct.add(clip)
        staged.add_staged(pickle.loads(pickle.dumps(stager(clip))))
    assert json.dumps(direct.result()[0]) == json.dumps(staged.result()[0])
    assert direct.result()[1] == staged.result()[1]
    with pytest.raises(ClipError, match="used twice"):
        staged.add_staged(stager(clips[0]))


@pytest.mark.parametrize("fmt", ["glb", "gltf"])
def test_a_head_holding_the_writers_marks_is_written_as_in_memory(fmt):
    """The writer splices accessors, animations and the data URI in at marks in the head's
    JSON; a head that holds those very strings (a batch stamp's extras, say) is still
    written as the in-memory document says."""
    odd = {"x": ["\u0001U", "\u0001A", "\u0001B", "\u0001nodes"], "uri": "\u0001U",
           "accessors": "\u0001A"}
    for clips in (CLIPS, []):
        document, blob, index = head(SKELETON)
        document = {**document, "asset": {**document["asset"], "extras": odd}}
        out = io.BytesIO()
        with GltfWriter(document, blob, index, spool=True) as writer:
            for clip in clips:
                writer.add(clip)
            writer.write(out, fmt)
        emitted = emit_gltf(SKELETON, clips)
        wanted = GltfOutput({**emitted.document,
                             "asset": {**emitted.document["asset"], "extras": odd}},
                            emitted.blob)
        assert out.getvalue() == (wanted.glb() if fmt == "glb" else wanted.gltf().encode())
