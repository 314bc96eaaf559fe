"""Routes around the map's footprints (visibility graph)."""

import numpy as np
import pytest

from aihgm.components.locomotion.route import _crosses, plan_route


def _clear(path, start, boxes):
    points = [np.asarray(start, float)] + path
    return not any(_crosses(a, b, box) for a, b in zip(points, points[1:]) for box in boxes)


def test_a_straight_line_when_nothing_is_in_the_way():
    path = plan_route((0, 0), (2, 0), [(0.5, 1.0, 1.0, 2.0)], 0.2)
    assert len(path) == 1 and np.allclose(path[0], (2, 0))


def test_the_route_goes_around_a_table_and_is_shortest_through_its_corners():
    table = (0.5, -0.5, 1.5, 0.5)
    path = plan_route((0, 0.1), (2, 0.1), [table], 0.3)
    grown = (0.2, -0.8, 1.8, 0.8)
    assert len(path) == 3 and _clear(path, (0, 0.1), [grown])
    assert all(p[1] > 0.8 for p in path[:2])  # (over the top: the start and goal lie above the middle)


def test_an_end_close_to_a_table_steps_out_of_its_margin_first_never_through_it():
    table = (0.5, -0.5, 1.5, 0.5)
    path = plan_route((0.35, 0), (2.0, 0.0), [table], 0.3)
    assert np.isclose(path[0][1], 0.85) or np.isclose(path[0][1], -0.85) or path[0][0] < 0.2
    assert _clear(path, (0.35, 0), [table]) and np.allclose(path[-1], (2.0, 0.0))


def test_no_route_is_named():
    walls = [(-1, 1, 1, 1.1), (-1, -1.1, 1, -1), (-1.1, -1, -1, 1), (1, -1, 1.1, 1)]
    with pytest.raises(ValueError, match="no route"):
        plan_route((0, 0), (3, 0), walls, 0.1)
