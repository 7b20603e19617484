"""The reset path's shortcuts give the bits of what they replace (numpy's linspace and interp, the full
crossing search, einsum's bounding boxes); test_geometry_digest pins the geometry they produce as a whole."""

from __future__ import annotations

import numpy as np
import pytest

from mjlumen.lumen import Lumen, LumenParams
from mjlumen.model import _boxes, _layout, _planar_half, compile_model, write_lumen
from mjlumen.tree.arc import FIRST_ROWS as _FIRST_ROWS
from mjlumen.tree.arc import first_crossing as _first_crossing
from mjlumen.tree.arc import in_unit_square as _in_unit_square
from mjlumen.tree.arc import interp_index as _interp_index
from mjlumen.tree.arc import linspace as _linspace
from mjlumen.tree.geometry import find_crossing as _find_crossing_walls


def _bits(a) -> bytes:
    return np.ascontiguousarray(a).tobytes()


def test_linspace_is_numpys():
    rng = np.random.default_rng(0)
    for _ in range(2000):
        start, stop = rng.uniform(-0.3, 0.3, 2) * 10.0 ** rng.integers(-6, 1)
        num = int(rng.integers(2, 200))
        assert _bits(_linspace(start, stop, num)) == _bits(np.linspace(start, stop, num))
    assert _bits(_linspace(0.25, 0.25, 7)) == _bits(np.linspace(0.25, 0.25, 7))


def test_interp_index_is_numpys():
    rng = np.random.default_rng(1)
    for _ in range(2000):
        grid = np.cumsum(rng.uniform(0.0, 1e-3, int(rng.integers(2, 90))))
        x = float(rng.uniform(0, len(grid) - 1)) if rng.random() < 0.8 else float(rng.integers(0, len(grid)))
        assert _interp_index(x, grid) == float(np.interp(x, np.arange(len(grid)), grid))


def _full_first_crossing(pa, pb):
    """The search over every edge pair at once (the code before the two blocks)."""
    ax, ay = pa[:-1, 0, None], pa[:-1, 1, None]
    rx, ry = pa[1:, 0, None] - ax, pa[1:, 1, None] - ay
    bx, by = pb[:-1, 0], pb[:-1, 1]
    qx, qy = pb[1:, 0] - bx, pb[1:, 1] - by
    dx, dy = bx - ax, by - ay
    den = rx * qy - ry * qx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (dx * qy - dy * qx) / den
        u = (dx * ry - dy * rx) / den
    ok = (den != 0.0) & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
    if not ok.any():
        return None
    ii, jj = np.nonzero(ok)
    k = int(np.argmin(ii + t[ii, jj]))
    return float(ii[k] + t[ii[k], jj[k]]), float(jj[k] + u[ii[k], jj[k]])


def test_first_crossing_is_the_full_search():
    rng = np.random.default_rng(2)
    late = none = 0
    for _ in range(600):
        pa = np.cumsum(rng.normal(0.0, 1.0, (int(rng.integers(2, 60)), 2)), axis=0)
        pb = np.cumsum(rng.normal(0.0, 1.0, (int(rng.integers(2, 60)), 2)), axis=0) + rng.normal(0.0, 3.0, 2)
        if rng.random() < 0.2:  # shared vertices and collinear edges
            shared = min(len(pa), len(pb)) // 2
            pb[:shared] = pa[:shared]
        expected = _full_first_crossing(pa, pb)
        assert _first_crossing(pa, pb) == expected
        none += expected is None
        late += expected is not None and expected[0] >= _FIRST_ROWS
    assert late > 10 and none > 10  # both blocks and no crossing were exercised


def test_unit_square_test_is_the_comparisons():
    values = np.array([-np.inf, -1.0, -0.0, 0.0, 1e-300, 0.5, 1.0 - 2**-53, 1.0, 1.0 + 2**-52, 2.0, np.inf, np.nan])
    t, u = np.meshgrid(values, values)
    expected = (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
    assert (_in_unit_square(t, u) == expected).all()


def _full_crossing_walls(walls):
    """The pair test before (every pair's shared ends checked, four gathers per end)."""
    names = []
    for name, pl in walls.items():
        names.extend([name] * (len(pl) - 1))
    a0 = np.concatenate([pl[:-1] for pl in walls.values()])
    a1 = np.concatenate([pl[1:] for pl in walls.values()])
    r = a1 - a0
    i, j = np.triu_indices(len(a0), 1)
    rix, riy, rjx, rjy = r[i, 0], r[i, 1], r[j, 0], r[j, 1]
    qx, qy = a0[j, 0] - a0[i, 0], a0[j, 1] - a0[i, 1]
    den = rix * rjy - riy * rjx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qx * rjy - qy * rjx) / den
        u = (qx * riy - qy * rix) / den
    hit = (den != 0.0) & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
    for end_i in (a0[i], a1[i]):
        for end_j in (a0[j], a1[j]):
            dx, dy = end_i[:, 0] - end_j[:, 0], end_i[:, 1] - end_j[:, 1]
            hit &= np.sqrt(dx * dx + dy * dy) >= 1e-12
    first = np.flatnonzero(hit)
    if not first.size:
        return None
    k = int(first[0])
    return names[i[k]], names[j[k]], a0[i[k]] + t[k] * r[i[k]]


def test_crossing_walls_found_as_before():
    rng = np.random.default_rng(3)
    found = 0
    for _ in range(300):
        walls = {f"w{k}": np.cumsum(rng.normal(0.0, 1.0, (int(rng.integers(2, 8)), 2)), axis=0) for k in range(4)}
        walls["w1"][0] = walls["w0"][-1]  # walls meeting at a corner
        expected = _full_crossing_walls(walls)
        got = _find_crossing_walls(walls)
        if expected is None:
            assert got is None
        else:
            found += 1
            assert got[:2] == expected[:2] and _bits(got[2]) == _bits(expected[2])
    assert found > 50
    assert _find_crossing_walls(Lumen(LumenParams.sample(np.random.default_rng(3))).walls) is None


@pytest.mark.parametrize("seed", [0, 1, 7, 43])
def test_planar_boxes_are_einsums(seed):
    model = compile_model()
    lumen = Lumen(LumenParams.sample(np.random.default_rng(seed)))
    write_lumen(model, lumen)
    written = _layout(model).written
    pos, quat, aabb = model.geom_pos[written], model.geom_quat[written], model.geom_aabb[written]
    low, high = _boxes(pos, quat, aabb)
    half = _planar_half(quat.T, aabb[:, 3], aabb[:, 4], aabb[:, 5]).T
    assert _bits(pos - half) == _bits(low) and _bits(pos + half) == _bits(high)
