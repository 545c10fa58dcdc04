"""Support polygons: half-planes, distance outside, projection, NAO feet."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fri_mpc.errors import ParameterError
from fri_mpc.support import SupportPolygon, nao_double_support, nao_sole

LEFT = nao_sole("left")


def test_nao_left_sole_extent():
    """Left sole: x in [-0.047, 0.110], y in [-0.038, 0.050] (docs/formulation.md, section 8 (Support polygons, contact and falls)); right mirrors y."""
    np.testing.assert_allclose(LEFT.vertices_m.min(0), [-0.047, -0.038])
    np.testing.assert_allclose(LEFT.vertices_m.max(0), [0.110, 0.050])
    np.testing.assert_allclose(nao_sole("right").vertices_m.min(0), [-0.047, -0.050])


def test_halfplanes_have_unit_outward_normals():
    """A p <= b inside; each row is a unit normal, so A p - b is the distance to the edge line."""
    np.testing.assert_allclose(np.linalg.norm(LEFT.A, axis=1), 1.0)
    assert LEFT.contains([0.0, 0.0]) and not LEFT.contains([0.12, 0.0])
    assert LEFT.signed_margin([0.0, 0.0]) == pytest.approx(-0.038)  # nearest edge: y = -0.038


def test_distance_outside_edge_and_corner():
    """Outside an edge the distance is perpendicular; beyond a corner it is Euclidean."""
    d = LEFT.distance_outside(np.array([[0.2, 0.0], [0.0, 0.063], [0.113, 0.054], [0.0, 0.0]]))
    np.testing.assert_allclose(d, [0.09, 0.013, math.hypot(0.003, 0.004), 0.0], atol=1e-15)


def test_projection_lands_on_the_boundary():
    """Projection is the identity inside and the nearest boundary point outside."""
    pts = np.array([[0.2, 0.0], [0.2, 0.2], [0.01, 0.02]])
    proj = LEFT.project(pts)
    np.testing.assert_allclose(proj, [[0.110, 0.0], [0.110, 0.050], [0.01, 0.02]], atol=1e-15)
    # the residual equals the distance outside
    np.testing.assert_allclose(np.linalg.norm(pts - proj, axis=1), LEFT.distance_outside(pts), atol=1e-15)


def test_rotated_polygon_couples_axes():
    """A sole yawed by 30 deg: a point on its rotated x axis keeps the rotated distance."""
    yaw = math.radians(30)
    rot = LEFT.transformed((0.1, 0.2), yaw)
    direction = np.array([math.cos(yaw), math.sin(yaw)])
    p = np.array([0.1, 0.2]) + 0.15 * direction  # 0.04 beyond the toe along the foot axis
    assert rot.distance_outside(p) == pytest.approx(0.04, abs=1e-12)
    np.testing.assert_allclose(rot.project(p), np.array([0.1, 0.2]) + 0.110 * direction, atol=1e-12)


def test_double_support_hull():
    """Both soles, ankles 0.10 m apart: the hull spans y in [-0.100, 0.100]."""
    hull = nao_double_support(0.10)
    np.testing.assert_allclose(hull.vertices_m.min(0), [-0.047, -0.100], atol=1e-15)
    np.testing.assert_allclose(hull.vertices_m.max(0), [0.110, 0.100], atol=1e-15)


@pytest.mark.parametrize(
    "verts,why",
    [
        ([[0, 0], [1, 0]], "at least 3"),
        ([[0, 0], [1, 0], [2, 0]], "non-zero area"),
        ([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.9]], "convex"),
        ([[0, 0], [1, 0], [float("nan"), 1]], "finite"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "cross"),  # a bow tie: every point on the hull, edges (0,0)-(1,1) and (1,0)-(0,1) cross
    ],
)
def test_bad_polygons_are_refused(verts, why):
    """Fewer than 3 points, zero area, a non-convex set, NaN: ParameterError saying why."""
    with pytest.raises(ParameterError, match=why):
        SupportPolygon.from_vertices(verts)


@pytest.mark.parametrize(
    "verts",
    [
        [[0, 0], [1, 0], [1, 1], [0, 1]],  # counter-clockwise
        [[1, 1], [1, 0], [0, 0], [0, 1]],  # clockwise, from another vertex
        [[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]],  # closed by repeating the first vertex
    ],
)
def test_any_boundary_order_gives_the_unit_square(verts):
    """Both directions round the boundary, from any vertex, give the same square: area 1, CCW vertices."""
    poly = SupportPolygon.from_vertices(verts)
    x, y = poly.vertices_m[:, 0], poly.vertices_m[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(1.0, abs=1e-15)  # shoelace, > 0: CCW


def test_unbounded_support_never_excludes():
    """The unbounded polygon has no half-planes: distance 0, projection identity."""
    u = SupportPolygon.unbounded()
    assert u.A.shape == (0, 2)
    assert u.distance_outside([5.0, -3.0]) == 0.0
    np.testing.assert_allclose(u.project([5.0, -3.0]), [5.0, -3.0])


@pytest.mark.parametrize("poly", [LEFT, nao_double_support(0.1), LEFT.transformed((0.02, -0.01), 0.4)], ids=["left", "double", "yawed"])
def test_contains_xy_agrees_with_the_array_test(poly):
    """The one-point float test and the vectorised one decide the same for points on a grid around the sole."""
    xs, ys = np.meshgrid(np.linspace(-0.2, 0.25, 61), np.linspace(-0.2, 0.25, 61))
    pts = np.column_stack([xs.ravel(), ys.ravel()])
    expected = poly.contains(pts)
    assert 0 < expected.sum() < len(pts)  # the grid straddles the sole
    assert [poly.contains_xy(x, y) for x, y in pts.tolist()] == expected.tolist()


@pytest.mark.parametrize("poly", [LEFT, nao_double_support(0.1), LEFT.transformed((0.02, -0.01), 0.4)], ids=["left", "double", "yawed"])
def test_excess_xy_is_the_signed_margin_of_one_point(poly):
    """max(A p - b) on plain floats equals the vectorised signed margin (to rounding of the two sums),
    inside (negative) and outside (positive); unbounded support gives -inf; a NaN stays NaN."""
    xs, ys = np.meshgrid(np.linspace(-0.2, 0.25, 41), np.linspace(-0.2, 0.25, 41))
    pts = np.column_stack([xs.ravel(), ys.ravel()])
    expected = poly.signed_margin(pts)
    got = np.array([poly.excess_xy(x, y) for x, y in pts.tolist()])
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)
    assert (got < 0).any() and (got > 0).any()
    assert SupportPolygon.unbounded().excess_xy(1.0, 2.0) == -np.inf
    assert np.isnan(poly.excess_xy(np.nan, 0.0))
