"""The BVH's numpy formatter writes the text ``%`` writes, byte for byte."""
from __future__ import annotations

import numpy as np
import pytest

from live.render.bvh import _POS_DECIMALS, _ROT_DECIMALS, motion_table
from live.render.decimal_text import percent_rows, rows_text
from tests.support.motion_support import RIGS, planned


def test_edge_values_read_as_percent_writes_them() -> None:
    # signed zeros, values that round to zero from either side, exact halves of
    # the last decimal (rint rounds them to even, as np.round does), carries
    # into the whole part, wide whole parts, and the gimbal's +-90 / 180
    rows = np.array([
        [-0.0, 0.0, -1e-7, -4e-6, 5e-6, -5e-6, 0.5e-5, -0.5e-5, 1.5e-5],
        [0.9999996, -0.9999996, 999.9999996, -2.5e-5, 2.5e-5, 179.999996, -180.0, 90.0, -90.0],
        [123456.25, -98765.4321, 1e-6, 5e-7, -5e-7, 0.000015, -0.000025, 12.345675, -12.345675],
    ])
    decimals = [6, 6, 6, 5, 5, 5, 5, 5, 5]
    assert rows_text(rows, decimals) == percent_rows(rows, decimals)
    assert rows_text(rows, decimals).splitlines()[0].split()[:3] == \
        ["0.000000", "0.000000", "0.000000"]


def test_random_tables_and_other_decimals() -> None:
    rng = np.random.default_rng(3)
    for decimals in ([6, 6, 6, 5, 5, 5], [1, 2, 3, 4], [5, 6, 5, 6], [3]):
        table = rng.normal(0.0, 50.0, (400, len(decimals)))
        table[::7] = np.round(table[::7], 2) + 0.5 * 10.0 ** -np.array(decimals)  # halves
        table[::11] *= 1e-6
        assert rows_text(table, decimals) == percent_rows(table, decimals)


def test_what_the_fast_path_cannot_write_falls_back() -> None:
    table = np.array([[1.0, np.nan], [np.inf, -2.0], [3e7, 0.5]])
    assert rows_text(table, [5, 5]) == percent_rows(table, [5, 5])
    assert rows_text(np.array([[1.5]]), [9]) == percent_rows(np.array([[1.5]]), [9])
    assert rows_text(np.zeros((0, 3)), [5, 5, 5]) == ""
    with pytest.raises(ValueError):
        rows_text(np.zeros((2, 3)), [5, 5])


@pytest.mark.parametrize("piece", ["demo", "reel"])
@pytest.mark.parametrize("name", RIGS)
def test_a_rendered_clip_reads_as_percent_writes_it(piece: str, name: str) -> None:
    """Real music solved on every rig: the table the BVH writer formats."""
    p = planned(piece, name)
    table = motion_table(p.rig, p.pose(np.arange(0.0, 20.0, 1.0 / 60.0)))
    decimals = [_POS_DECIMALS] * 3 + [_ROT_DECIMALS] * (table.shape[1] - 3)
    assert rows_text(table, decimals) == percent_rows(table, decimals)
