"""Hands written below the head circle stay below the chin as the conformance judge sees them
(solve/reach.py, solve/touch.py): a hold whose hand the arm turns off what is written keeps
its point below the chin (EAT), and a touch of the face from below hangs the hand under it
(HOME's cheek, WATER's chin)."""

from slcompile.compiler import choose_avatar, compile_to_gltf
from slcompile.conformance import judge
from slcompile.syntax import parse

EAT = "AS18506S2eb0cS33b00M527x548S33b00482x482S18506488x520S2eb0c512x516"
HOME = "AS18517S20500S30004M531x546S30004482x482S20500521x495S18517500x519"
WATER = "M518x542S18717490x518S30004482x483S20600467x518"


def _rules(fsw):
    out = compile_to_gltf([parse(fsw, fmt="fsw")], avatar=choose_avatar("man"), mesh=False)
    return judge(out.gltf.glb(), only=["location", "contact"]).rules


def test_turned_hold_written_below_stays_below_the_chin():
    location = _rules(EAT)["location"]
    assert location.judged == 1 and location.passed == 1


def test_touches_from_below_keep_the_hand_under_the_chin_and_touch():
    for fsw in (HOME, WATER):
        rules = _rules(fsw)
        assert rules["location"].judged == rules["location"].passed == 1, fsw
        assert rules["contact"].judged == rules["contact"].passed == 1, fsw
