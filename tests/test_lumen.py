"""Tests of mjlumen.lumen (pure geometry)."""

import json
import math

import numpy as np
import pytest

from mjlumen.lumen import (
    DEFAULT_RANGES,
    SEGMENTS,
    SETUP_SEEDS,
    SETUPS,
    Lumen,
    LumenParams,
    Projection,
    setup_criteria,
)

D = 0.010
W = D / 2
THETA = math.radians(40.0)


def straight(**kw) -> LumenParams:
    base = {
        "diameter": D,
        "main_radius": math.inf,
        "bifurcation_distance": 0.030,
        "branch_radius": math.inf,
        "bifurcation_angle": THETA,
    }
    base.update(kw)
    return LumenParams(**base)


@pytest.fixture(scope="module")
def lum() -> Lumen:
    return Lumen(straight())


@pytest.fixture(scope="module")
def sampled() -> list[Lumen]:
    return [Lumen(LumenParams.sample(np.random.default_rng(seed))) for seed in range(200)]


def rot(a: float) -> np.ndarray:
    return np.array([math.cos(a), math.sin(a)])


def normal(a: float) -> np.ndarray:
    return np.array([-math.sin(a), math.cos(a)])


def cross2(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


# ---- straight lumen, exact values -----------------------------------------------------------------------


def test_straight_junction_closed_form(lum: Lumen) -> None:
    np.testing.assert_allclose(lum.bifurcation_point, [0.03, 0.0], atol=1e-15)
    # main inner wall y = W meets the branch right wall (line through P - W n(theta), direction theta)
    xc = (W + W * math.cos(THETA)) / math.sin(THETA)
    np.testing.assert_allclose(lum.carina, [0.03 + xc, W], atol=1e-12)
    assert lum.carina_arclength("main") == pytest.approx(xc, abs=1e-12)
    assert lum.carina_arclength("branch") == pytest.approx(xc, abs=1e-12)  # symmetric for equal diameters
    np.testing.assert_allclose(lum.outer_corner, [0.03 - W * math.tan(THETA / 2), W], atol=1e-12)
    assert lum.daughter_length == pytest.approx(xc + 3 * D)
    assert lum.half_width("trunk") == lum.half_width("main") == lum.half_width("branch") == W
    assert lum.segments == SEGMENTS == ("trunk", "main", "branch")
    assert lum.segment_length("trunk") == pytest.approx(0.03)
    assert lum.path_length("branch") == pytest.approx(0.03 + lum.daughter_length)


def test_straight_narrow_branch_corner_past_p() -> None:
    wb = 0.35 * D
    lum = Lumen(straight(branch_diameter=2 * wb))
    xc = (wb + W * math.cos(THETA)) / math.sin(THETA)
    np.testing.assert_allclose(lum.carina, [0.03 + xc, W], atol=1e-12)
    assert lum.carina_arclength("branch") == pytest.approx((W + wb * math.cos(THETA)) / math.sin(THETA))
    xk = (W * math.cos(THETA) - wb) / math.sin(THETA)
    assert xk > 0
    np.testing.assert_allclose(lum.outer_corner, [0.03 + xk, W], atol=1e-12)
    assert lum.half_width("branch") == pytest.approx(wb)


def test_straight_walls(lum: Lumen) -> None:
    w = lum.walls
    assert set(w) == {
        "wall_trunk_left",
        "wall_trunk_right",
        "wall_main_outer",
        "wall_main_inner",
        "wall_branch_outer",
        "wall_branch_inner",
        "wall_main_cap",
        "wall_branch_cap",
    }
    assert all(pl.shape == (2, 2) for pl in w.values())  # straight pieces are 2 points
    np.testing.assert_allclose(w["wall_trunk_right"], [[0, -W], [0.03, -W]], atol=1e-15)
    np.testing.assert_allclose(w["wall_trunk_left"], [[0, W], lum.outer_corner], atol=1e-15)
    np.testing.assert_allclose(w["wall_main_inner"][0], lum.carina)
    np.testing.assert_allclose(w["wall_branch_inner"][0], lum.carina)
    assert lum.wall_segments().shape == (8, 2, 2)
    xmin, ymin, xmax, ymax = lum.bounds()
    assert xmin == 0.0 and ymin == pytest.approx(-W) and xmax == pytest.approx(0.03 + lum.daughter_length)
    tip = lum.bifurcation_point + lum.daughter_length * rot(THETA) + W * normal(THETA)
    assert ymax == pytest.approx(tip[1])


def test_straight_project(lum: Lumen) -> None:
    pr = lum.project(np.array([0.01, 0.002]))
    assert isinstance(pr, Projection)
    assert pr.segment == "trunk" and pr.arclength == pytest.approx(0.01) and pr.lateral == pytest.approx(0.002)
    assert pr.tangent_angle == 0.0
    pr = lum.project(np.array([0.05, -0.001]))
    assert pr.segment == "main" and pr.arclength == pytest.approx(0.02) and pr.lateral == pytest.approx(-0.001)
    q = lum.bifurcation_point + 0.02 * rot(THETA) + 0.001 * normal(THETA)
    pr = lum.project(q)
    assert pr.segment == "branch" and pr.arclength == pytest.approx(0.02) and pr.lateral == pytest.approx(0.001)
    assert pr.tangent_angle == pytest.approx(THETA)
    # P itself and points abreast of P resolve to the trunk
    assert lum.project(lum.bifurcation_point).segment == "trunk"
    assert lum.project(np.array([0.03, 0.004])).segment == "trunk"
    # behind P but inside the branch tube near the outer corner: still trunk
    assert lum.project(np.array([0.029, 0.0045])).segment == "trunk"
    # beyond the carina on each side
    c = lum.carina
    assert lum.project(c + np.array([0.002, -0.001])).segment == "main"
    assert lum.project(c + 0.002 * rot(THETA) + 0.001 * normal(THETA)).segment == "branch"
    # just past P, closer to main / to branch
    assert lum.project(np.array([0.031, -0.002])).segment == "main"
    assert lum.project(lum.bifurcation_point + 0.003 * rot(THETA) + 0.0005 * normal(THETA)).segment == "branch"


def test_straight_geodesic(lum: Lumen) -> None:
    a = np.array([0.01, 0.0])
    b = lum.bifurcation_point + 0.02 * rot(THETA)
    m = np.array([0.05, 0.001])
    assert lum.geodesic_distance(a, b) == pytest.approx(0.04)
    assert lum.geodesic_distance(m, b) == pytest.approx(0.04)
    assert lum.geodesic_distance(a, m) == pytest.approx(0.04)
    assert lum.geodesic_distance(a, np.array([0.02, -0.003])) == pytest.approx(0.01)
    assert lum.distance_to_goal(a, "branch", 0.02) == pytest.approx(0.04)
    assert lum.centerline_distance("main", 0.01, "branch", 0.02) == pytest.approx(0.03)
    assert lum.centerline_distance("branch", 0.01, "trunk", 0.02) == pytest.approx(0.02)


def test_straight_contains(lum: Lumen) -> None:
    assert lum.contains(np.array([0.0, 0.0]))
    assert not lum.contains(np.array([-1e-6, 0.0]))  # entrance plane
    assert lum.contains(np.array([0.01, 0.0049]))
    assert not lum.contains(np.array([0.01, 0.0051]))
    assert not lum.contains(np.array([0.01, -0.0051]))
    assert lum.contains(np.array([0.01, 0.0049]), margin=0.0)
    assert not lum.contains(np.array([0.01, 0.0045]), margin=-0.001)
    assert lum.contains(np.array([0.01, 0.0055]), margin=0.001)
    c = lum.carina
    bisector = rot(0.5 * THETA)
    assert not lum.contains(c + 1e-5 * bisector)
    assert lum.contains(c - 1e-5 * bisector)
    k = lum.outer_corner
    assert not lum.contains(k + np.array([-1e-5, 1e-6]))  # left of the corner: above the trunk wall
    assert lum.contains(k + 1e-4 * rot(THETA) - 1e-5 * normal(THETA))  # along the branch wall, inside
    end = lum.point_at("main", lum.daughter_length)[0]
    assert lum.contains(end - np.array([1e-6, 0.0]))
    assert not lum.contains(end + np.array([1e-6, 0.0]))  # end cap
    assert lum.contains(end + np.array([1e-6, 0.0]), margin=1e-5)


# ---- curved lumens, conventions -------------------------------------------------------------------------


@pytest.mark.parametrize("radius", [0.1, -0.1])
def test_curved_trunk_on_circle(radius: float) -> None:
    lum = Lumen(straight(main_radius=radius))
    p = lum.bifurcation_point
    center = np.array([0.0, radius])
    assert np.linalg.norm(p - center) == pytest.approx(abs(radius), abs=1e-12)
    assert lum.bifurcation_heading == pytest.approx(0.03 / radius)
    np.testing.assert_allclose(p, [abs(radius) * math.sin(0.3), radius * (1 - math.cos(0.3))], atol=1e-12)
    assert np.sign(p[1]) == np.sign(radius)  # positive radius curves left
    pr = lum.project(np.array([0.0, 0.001]))
    assert pr.segment == "trunk" and pr.arclength == pytest.approx(0.0, abs=1e-12)
    assert pr.lateral == pytest.approx(0.001)


@pytest.mark.parametrize("angle", [THETA, -THETA])
@pytest.mark.parametrize("radius", [math.inf, 0.08, -0.08])
def test_branch_side_sign(angle: float, radius: float) -> None:
    lum = Lumen(straight(main_radius=radius, bifurcation_angle=angle))
    p, h = lum.bifurcation_point, lum.bifurcation_heading
    end = lum.point_at("branch", 0.02)[0]
    assert np.sign(cross2(rot(h), end - p)) == np.sign(angle)
    assert np.sign(cross2(rot(h), lum.carina - p)) == np.sign(angle)
    near = "left" if angle > 0 else "right"
    np.testing.assert_allclose(lum.walls[f"wall_trunk_{near}"][-1], lum.outer_corner)
    assert lum.contains(end)


def test_point_at_project_roundtrip(sampled: list[Lumen]) -> None:
    rng = np.random.default_rng(1)
    for lum in sampled[:50]:
        for seg in lum.segments:
            length = lum.segment_length(seg)
            lo = 0.3 * lum.half_width(seg) if seg == "trunk" else lum.carina_arclength(seg) + lum.half_width(seg)
            for s in rng.uniform(lo, length - 1e-4, size=5):
                pt, ang = lum.point_at(seg, s)
                pr = lum.project(pt)
                assert pr.segment == seg
                assert abs(pr.arclength - s) < 1e-6 and abs(pr.lateral) < 1e-6
                assert abs(math.remainder(pr.tangent_angle - ang, 2 * math.pi)) < 1e-9
                lat = 0.5 * lum.half_width(seg)
                pr2 = lum.project(pt + lat * normal(ang))
                assert pr2.segment == seg and abs(pr2.lateral - lat) < 1e-9 and abs(pr2.arclength - s) < 1e-6
    with pytest.raises(ValueError, match="arclength"):
        sampled[0].point_at("main", -0.001)
    with pytest.raises(ValueError, match="segment"):
        sampled[0].point_at("foo", 0.0)


def test_geodesic_properties(sampled: list[Lumen]) -> None:
    lum = sampled[3]
    rng = np.random.default_rng(2)
    x0, y0, x1, y1 = lum.bounds()
    pts = rng.uniform([x0, y0], [x1, y1], size=(400, 2))
    pts = pts[lum.contains_many(pts)][:40]
    for a in pts:
        for b in pts[:10]:
            assert lum.geodesic_distance(a, b) == pytest.approx(lum.geodesic_distance(b, a), abs=1e-15)
        pa = lum.project(a)
        for seg in ("main", "branch"):
            s = 0.5 * lum.daughter_length
            q = lum.point_at(seg, s)[0]
            if pa.segment == seg:
                expect = abs(pa.arclength - s)
            elif pa.segment == "trunk":
                expect = lum.segment_length("trunk") - pa.arclength + s
            else:
                expect = pa.arclength + s
            assert lum.geodesic_distance(a, q) == pytest.approx(expect, abs=1e-9)


def test_vectorised_matches_scalar(sampled: list[Lumen]) -> None:
    rng = np.random.default_rng(3)
    for lum in sampled[:20]:
        x0, y0, x1, y1 = lum.bounds()
        pts = rng.uniform([x0 - 0.002, y0 - 0.002], [x1 + 0.002, y1 + 0.002], size=(300, 2))
        k, s, lat, ang = lum.project_many(pts)
        inside = lum.contains_many(pts)
        inside_m = lum.contains_many(pts, margin=-0.001)
        for i, q in enumerate(pts):
            pr = lum.project(q)
            assert SEGMENTS[k[i]] == pr.segment
            assert s[i] == pytest.approx(pr.arclength, abs=1e-12) and lat[i] == pytest.approx(pr.lateral, abs=1e-12)
            assert ang[i] == pytest.approx(pr.tangent_angle, abs=1e-12)
            assert inside[i] == lum.contains(q) and inside_m[i] == lum.contains(q, margin=-0.001)


def _inside_polygon(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Even-odd ray casting."""
    a, b = poly, np.roll(poly, -1, axis=0)
    x, y = pts[:, 0:1], pts[:, 1:2]
    straddle = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xcross = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return (np.count_nonzero(straddle & (x < xcross), axis=1) % 2) == 1


def _dist_to_edges(edges: np.ndarray, pts: np.ndarray) -> np.ndarray:
    a, d = edges[None, :, 0], (edges[:, 1] - edges[:, 0])[None]
    t = np.clip(np.sum((pts[:, None] - a) * d, -1) / np.sum(d * d, -1), 0.0, 1.0)
    return np.linalg.norm(pts[:, None] - a - t[..., None] * d, axis=-1).min(axis=1)


def test_contains_matches_walls(sampled: list[Lumen]) -> None:
    """The union of tubes is the region bounded by the walls (+ entrance), away from the chord tolerance."""
    rng = np.random.default_rng(4)
    for lum in sampled[:40]:
        x0, y0, x1, y1 = lum.bounds()
        pts = rng.uniform([x0 - 0.002, y0 - 0.002], [x1 + 0.002, y1 + 0.002], size=(3000, 2))
        far = _dist_to_edges(lum.wall_segments(), pts) > 2 * lum.max_sagitta + 1e-9
        np.testing.assert_array_equal(lum.contains_many(pts)[far], _inside_polygon(lum.outline(), pts)[far])


def test_centerline_samples(sampled: list[Lumen]) -> None:
    for lum in sampled[:10]:
        for seg in lum.segments:
            cl = lum.centerline(seg)
            assert cl.points.shape == cl.tangents.shape == (len(cl.arclength), 2)
            assert np.all(np.diff(cl.arclength) <= 2.5e-4 + 1e-12)
            assert cl.arclength[-1] == pytest.approx(lum.segment_length(seg))
            np.testing.assert_allclose(np.linalg.norm(cl.tangents, axis=1), 1.0)
            seglen = np.linalg.norm(np.diff(cl.points, axis=0), axis=1)
            np.testing.assert_allclose(seglen, np.diff(cl.arclength), rtol=1e-4)
            assert lum.contains_many(cl.points).all()  # centerlines are inside, end points included
            assert all(lum.contains(q) for q in cl.points[::20])


# ---- validation -----------------------------------------------------------------------------------------


INVALID = [
    ("diameter", {"diameter": math.nan}),
    ("diameter", {"diameter": math.inf}),
    ("diameter", {"diameter": 0.0005}),
    ("diameter", {"diameter": 0.06, "bifurcation_distance": 0.1}),
    ("branch_diameter", {"branch_diameter": 0.0005}),
    ("branch_diameter", {"branch_diameter": 0.012}),
    ("main_radius", {"main_radius": math.nan}),
    ("main_radius", {"main_radius": 0.003}),
    ("main_radius", {"main_radius": -0.012}),
    ("branch_radius", {"branch_radius": 0.005}),
    ("branch_radius", {"branch_radius": math.nan}),
    ("bifurcation_angle", {"bifurcation_angle": 0.0}),
    ("bifurcation_angle", {"bifurcation_angle": -2.0}),
    ("bifurcation_angle", {"bifurcation_angle": math.inf}),
    ("bifurcation_distance", {"bifurcation_distance": 0.005}),
    ("bifurcation_distance", {"bifurcation_distance": -0.01}),
    ("bifurcation_distance", {"bifurcation_distance": 0.3}),
    ("main_radius", {"main_radius": 0.02, "bifurcation_distance": 0.04}),
    ("bifurcation_distance", {"main_radius": 0.02, "bifurcation_distance": 0.04}),
    ("diameter", {"diameter": "wide"}),
]


@pytest.mark.parametrize(("name", "kw"), INVALID)
def test_invalid_params(name: str, kw: dict) -> None:
    with pytest.raises(ValueError) as err:
        straight(**kw)
    assert name in str(err.value)


def test_radius_message_format() -> None:
    with pytest.raises(ValueError, match=r"main_radius=0.003 m: \|main_radius\| must exceed diameter/2 \+ margin"):
        straight(main_radius=0.003)


@pytest.mark.parametrize(
    ("robot", "name"),
    [
        (0.006, "diameter"),
        (0.0045, "branch_diameter"),
        (-0.001, "robot_diameter"),
        (math.nan, "robot_diameter"),
    ],
)
def test_robot_too_wide(robot: float, name: str) -> None:
    p = straight(branch_diameter=0.008)
    with pytest.raises(ValueError) as err:
        p.validate(robot_diameter=robot)
    assert f"{name}=" in str(err.value)
    p.validate(robot_diameter=0.002)


def test_branch_diameter_default() -> None:
    p = straight()
    assert p.branch_diameter == D
    assert straight(branch_diameter=None) == p


@pytest.mark.parametrize(
    ("kw", "pattern"),
    [
        (
            {"bifurcation_angle": math.radians(25), "branch_radius": -0.11},
            "walls intersect: wall_main_inner crosses wall_branch_inner",
        ),
        (
            {"bifurcation_angle": math.radians(-25), "branch_radius": 0.11},
            "walls intersect: wall_main_inner crosses wall_branch_inner",
        ),
        ({"bifurcation_angle": math.radians(25), "branch_radius": -0.04}, "no carina"),  # branch merges back
        ({"bifurcation_angle": math.radians(30), "main_radius": 0.05}, "no carina"),  # main bends into branch
        ({"main_radius": -0.0126, "bifurcation_distance": 0.019}, "behind the entrance"),
        ({"bifurcation_angle": 1e-4}, "bifurcation_angle"),
    ],
)
def test_geometric_errors(kw: dict, pattern: str) -> None:
    """LumenParams itself refuses a geometrically impossible lumen (it builds the walls to check)."""
    with pytest.raises(ValueError, match=pattern):
        straight(**kw)


def _segment_distance(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance [m] from each of (k, 2) points to a polyline (n, 2)."""
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    t = np.clip(((points[:, None] - a[None]) * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-24), 0.0, 1.0)
    return np.linalg.norm(points[:, None] - (a[None] + t[..., None] * ab[None]), axis=-1).min(axis=1)


def _hausdorff(a: np.ndarray, b: np.ndarray) -> float:
    return float(max(_segment_distance(a, b).max(), _segment_distance(b, a).max()))


LARGE_RADII = [1e3, 3e3, 1e4, 1e6, 5e7, 9.9e7, 1e8, 1.01e8, 1e9, 1e12, 1e15, 1e50, 1e100, 1e300, math.inf]


@pytest.mark.parametrize("setup", ["A", "D"])
@pytest.mark.parametrize("name", ["main_radius", "branch_radius"])
def test_large_radii_are_continuous_with_straight(setup: str, name: str) -> None:
    """A radius of kilometres and beyond builds (no ZeroDivisionError, no 'no carina') and is as good as inf.

    The departure of an arc from its tangent over a path L is L²/2R; L < 1.5 m in any valid lumen.
    """
    from mjlumen.model import build_model

    base = SETUPS[setup].to_dict()
    if setup == "D" and name == "main_radius":
        base = {**base, "main_radius": math.inf}  # D's curved trunk: its branch is the finite-radius one
    straight_lumen = Lumen(LumenParams(**{**base, name: math.inf}))
    rng = np.random.default_rng(0)
    xmin, ymin, xmax, ymax = straight_lumen.bounds()
    probes = rng.uniform((xmin, ymin), (xmax, ymax), size=(200, 2))
    reference = straight_lumen.project_many(probes)
    for radius in LARGE_RADII:
        for signed in (radius, -radius):
            lumen = Lumen(LumenParams(**{**base, name: signed}))
            tolerance = 1.5**2 / (2 * radius) + 1e-7
            assert lumen.walls.keys() == straight_lumen.walls.keys()
            for wall, polyline in straight_lumen.walls.items():
                assert _hausdorff(lumen.walls[wall], polyline) <= tolerance, (signed, wall)
            for point in ("carina", "outer_corner", "bifurcation_point"):
                assert np.linalg.norm(getattr(lumen, point) - getattr(straight_lumen, point)) <= tolerance
            segment, arclength, lateral, _ = lumen.project_many(probes)
            same = segment == reference[0]  # a probe on a tie between segments may switch
            assert same.mean() > 0.97
            assert np.abs(arclength - reference[1])[same].max() <= tolerance
            assert np.abs(lateral - reference[2])[same].max() <= tolerance
            if radius in (1e4, 1e8, 1e300):
                build_model(lumen).compile()  # the walls are valid MuJoCo capsules


def test_numpy_numbers_and_huge_integers_in_params() -> None:
    p = straight(diameter=np.float32(D), bifurcation_distance=np.float64(0.03), bifurcation_angle=np.float16(0.7))
    assert all(type(v) is float for v in p.to_dict().values())
    assert straight(main_radius=np.int64(5)).main_radius == 5.0
    assert straight(main_radius=10**400).main_radius == math.inf  # beyond the float range: straight
    assert straight(branch_radius=-(10**400)).branch_radius == -math.inf
    with pytest.raises(ValueError, match="bifurcation_distance"):
        straight(bifurcation_distance=10**400)
    for name, value in (("diameter", True), ("main_radius", np.True_), ("diameter", None), ("diameter", 1j)):
        with pytest.raises(TypeError, match=f"^{name}=.*must be a number"):
            straight(**{name: value})


# ---- serialisation --------------------------------------------------------------------------------------


@pytest.mark.parametrize("radii", [(math.inf, math.inf), (-math.inf, 0.05), (0.1, -math.inf), (-0.07, 0.09)])
def test_roundtrip(radii: tuple[float, float]) -> None:
    p = straight(main_radius=radii[0], branch_radius=radii[1], branch_diameter=0.0087)
    assert LumenParams.from_dict(p.to_dict()) == p
    s = p.to_json()
    json.loads(s, parse_constant=lambda c: pytest.fail(f"non-standard JSON constant {c}"))
    assert LumenParams.from_json(s) == p
    for k, v in zip(("main_radius", "branch_radius"), radii, strict=True):
        if math.isinf(v):
            assert json.loads(s)[k] == ("inf" if v > 0 else "-inf")


def test_from_dict_rejects_bad_keys() -> None:
    d = straight().to_dict()
    with pytest.raises(ValueError, match=r"unknown.*colour"):
        LumenParams.from_dict({**d, "colour": 1.0})
    d.pop("main_radius")
    with pytest.raises(ValueError, match=r"missing.*main_radius"):
        LumenParams.from_dict(d)
    d = straight().to_dict()
    d.pop("branch_diameter")
    assert LumenParams.from_dict(d).branch_diameter == D
    with pytest.raises(ValueError, match="main_radius"):
        LumenParams.from_dict({**d, "main_radius": "straight"})
    with pytest.raises(TypeError):
        LumenParams.from_json("[1, 2]")
    with pytest.raises(TypeError, match="diameter"):
        LumenParams.from_dict({**d, "diameter": [0.01]})


# ---- sampling and setups --------------------------------------------------------------------------------


def test_sample_valid_and_deterministic(sampled: list[Lumen]) -> None:
    r = DEFAULT_RANGES
    for seed, lum in enumerate(sampled):
        p = lum.params
        assert p == LumenParams.sample(np.random.default_rng(seed))
        p.validate(robot_diameter=0.002)
        assert r.diameter[0] <= p.diameter <= r.diameter[1]
        assert r.branch_diameter_ratio[0] <= p.branch_diameter / p.diameter <= r.branch_diameter_ratio[1]
        assert r.bifurcation_distance[0] <= p.bifurcation_distance <= r.bifurcation_distance[1]
        assert math.isinf(p.main_radius) or r.main_radius[0] <= abs(p.main_radius) <= r.main_radius[1]
        assert math.isinf(p.branch_radius) or r.branch_radius[0] <= abs(p.branch_radius) <= r.branch_radius[1]
        assert r.bifurcation_angle[0] <= abs(p.bifurcation_angle) <= r.bifurcation_angle[1]
    params = [lum.params for lum in sampled]
    assert len(set(params)) == len(params)
    assert any(math.isinf(p.main_radius) for p in params) and any(p.bifurcation_angle < 0 for p in params)


def test_setups() -> None:
    assert set(SETUPS) == set(SETUP_SEEDS) == {"A", "B", "C", "D"}
    for k, seed in SETUP_SEEDS.items():
        assert SETUPS[k] == LumenParams.sample(np.random.default_rng(seed))
        assert setup_criteria(k, SETUPS[k])
        Lumen(SETUPS[k])
    a, b, c, d = (SETUPS[k] for k in "ABCD")
    assert a.bifurcation_angle > 0 and b.bifurcation_angle < 0
    assert math.isinf(a.main_radius) or abs(a.main_radius) >= 0.15
    assert c.main_radius * c.bifurcation_angle < 0
    assert math.isfinite(d.main_radius) and abs(d.bifurcation_angle) >= math.radians(50)
    assert d.branch_diameter < d.diameter


# ---- walls ----------------------------------------------------------------------------------------------


def test_wall_sagitta(sampled: list[Lumen]) -> None:
    for lum in sampled[:100]:
        for name, pl in lum.walls.items():
            if len(pl) == 2:
                continue
            a, b, c = pl[:-2], pl[1:-1], pl[2:]
            area2 = np.abs(_cross(b - a, c - a))
            la, lb, lc = (np.linalg.norm(v, axis=1) for v in (b - a, c - b, c - a))
            radius = la * lb * lc / (2 * area2)  # circumradius of consecutive vertex triples
            chord = np.linalg.norm(np.diff(pl, axis=0), axis=1)
            r = np.concatenate([radius, radius[-1:]])
            sagitta = r - np.sqrt(r**2 - chord**2 / 4)
            assert sagitta.max() <= lum.max_sagitta * (1 + 1e-6), name
            assert sagitta.max() >= 0.3 * lum.max_sagitta, f"{name}: needlessly fine polyline"


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def test_no_wall_intersections(sampled: list[Lumen]) -> None:
    for lum in sampled:
        e = lum.wall_segments()
        a, r = e[:, 0], e[:, 1] - e[:, 0]
        q = a[None] - a[:, None]
        den = _cross(r[:, None], r[None])
        with np.errstate(divide="ignore", invalid="ignore"):
            t, u = _cross(q, r[None]) / den, _cross(q, r[:, None]) / den
        eps = 1e-9
        hit = (t > eps) & (t < 1 - eps) & (u > eps) & (u < 1 - eps)
        assert not hit.any()
        assert lum.bounds()[0] >= -1e-12
        # joints: corner, carina and caps are shared vertices
        w = lum.walls
        np.testing.assert_array_equal(w["wall_main_inner"][0], w["wall_branch_inner"][0])
        np.testing.assert_array_equal(w["wall_branch_outer"][0], lum.outer_corner)
        np.testing.assert_array_equal(w["wall_main_cap"], [w["wall_main_outer"][-1], w["wall_main_inner"][-1]])


def test_outward_normals(sampled: list[Lumen]) -> None:
    """A step along the outward normal from each edge midpoint leaves the lumen, the opposite step enters it."""
    eps = 2e-4  # > max_sagitta, << any lumen feature
    for lum in [Lumen(p) for p in SETUPS.values()] + sampled[:100]:
        for name, pl in lum.walls.items():
            n = lum.outward_normals(name)
            assert n.shape == (len(pl) - 1, 2)
            np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
            mid = 0.5 * (pl[:-1] + pl[1:])
            assert not lum.contains_many(mid + eps * n).any(), name
            assert lum.contains_many(mid - eps * n).all(), name


def test_the_largest_goal_fits_every_sampled_lumen():
    # The daughters end 3 diameters past their carinas and a goal must leave half a diameter: at the largest
    # goal the two meet exactly, so rounding must not refuse it (it did on 138 of 1,200 daughters).
    from mjlumen.lumen import MAX_GOAL_PAST_CARINA

    for seed in range(200):
        lumen = Lumen(LumenParams.sample(np.random.default_rng(seed)))
        for daughter in ("main", "branch"):
            arclength, point = lumen.goal(daughter, MAX_GOAL_PAST_CARINA)
            assert arclength <= lumen.segment_length(daughter) and np.isfinite(point).all()
