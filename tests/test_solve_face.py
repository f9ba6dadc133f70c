"""Face poses in time (solve/face.py): a face written in turn is one face, then the next, not
their sum; after a neutral pose the next one comes in only once the neutral phase is over.
Judged with the conformance face rule on the compiled clip."""

from __future__ import annotations

from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance import judge
from slcompile.syntax import parse

WHO = "M527x546S34600484x483S1e300487x520S22224509x524S33702478x500S33706510x499"
"""sgn4 WHO-11: a mouth pose (S346) held from the start, then the lips pursed one side and
then the other (S33702, S33706): summed with the first, the lip corners went the wrong way
(-1.9 of 3.6 mm)."""

EYEBROWS_UP = ("AS10012S1001aS22a00S22a10S10611S10619S31100S30a00M539x537S31100482x502"
               "S10619458x455S10012508x511S22a00523x489S22a10461x489S30a00481x462"
               "S10611516x455S1001a460x511")
"""sgn4 EYEBROWS UP: the brows neutral (S31100) in the first step, raised in the next: the
raise came in before the neutral step was over (4 mm off rest at its end)."""


def _face(fsw: str):
    glb = compile_to_gltf([parse(fsw)], avatar=choose_avatar("man"), mesh=False).gltf.glb()
    return judge(glb, only=["face"]).rules["face"]


def test_a_face_written_in_turn_replaces_the_one_before():
    face = _face(WHO)
    assert face.judged >= 2 and face.passed == face.judged, [str(f) for f in face.failures]


def test_after_a_neutral_pose_the_next_comes_in_once_its_step_is_over():
    face = _face(EYEBROWS_UP)
    assert face.judged >= 1 and face.passed == face.judged, [str(f) for f in face.failures]
