"""A touch of a site reached from below (solve/touch.py ``FROM_BELOW``) is made with the point
near the top of the hand, not the one nearest the throat along the site's outward normal."""

import numpy as np

from slcompile.solve.touch import FROM_BELOW, POINT_NAMES, TABLE_POINTS, Touch


def _touch(approach):
    points = np.zeros((1, len(TABLE_POINTS), 3))
    points[0, :, 1] = -0.2    # every point well below the wrist but two
    points[0, POINT_NAMES.index("index_tip")] = (0.0, 0.10, 0.0)     # on top
    points[0, POINT_NAMES.index("knuckles")] = (0.0, 0.0, -0.12)     # toward the throat
    return Touch(points, np.array([POINT_NAMES.index("middle_tip")]), np.array([True]),
                 approach)


def test_under_chin_is_reached_from_below_and_in_front():
    way = np.array(FROM_BELOW["under_chin"])
    assert way[1] < -0.8 and way[2] > 0.0 and abs(np.linalg.norm(way) - 1.0) < 1e-3


def test_from_below_touches_with_the_top_of_the_hand():
    hands = np.eye(3)[None]
    outward = np.array([[0.0, -0.7071, 0.7071]])    # under_chin's outward in sites.tsv
    along_normal = _touch(None).which(hands, outward)
    from_below = _touch(np.array([FROM_BELOW["under_chin"]])).which(hands, outward)
    assert POINT_NAMES[along_normal[0]] == "knuckles"
    assert POINT_NAMES[from_below[0]] == "index_tip"


def test_zero_approach_rows_keep_the_normal():
    hands = np.eye(3)[None]
    outward = np.array([[0.0, -0.7071, 0.7071]])
    assert POINT_NAMES[_touch(np.zeros((1, 3))).which(hands, outward)[0]] == "knuckles"
