"""Property: whatever the state, references, estimate and convex polygon, the CoP is inside."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from mpc_helpers import SMALL, constant_window
from scipy.spatial import ConvexHull, QhullError

from fri_mpc.mpc.polygons import inradius
from fri_mpc.mpc.solver import MPCSolver
from fri_mpc.support import SupportPolygon

#: how far outside a returned CoP may be: exact for the active-set solver; ADMM (OSQP,
#: eps_abs = eps_rel = 1e-6, polishing) is exact when polishing succeeds, else within
#: about eps_abs + eps_rel |z| (observed <= 5e-6 m); the controller projects the applied CoP
TOLERANCE_M = {"daqp": 1e-6, "osqp": 1e-5}
coord = st.floats(-0.15, 0.15, allow_nan=False)
pair = st.lists(st.floats(-0.2, 0.2), min_size=2, max_size=2)


@st.composite
def polygons(draw):
    pts = np.array(draw(st.lists(st.tuples(coord, coord), min_size=3, max_size=8)))
    try:
        hull = ConvexHull(pts)
    except QhullError:
        assume(False)
    assume(hull.volume > 1e-3)  # at least 10 cm^2: foot-sized, not a sliver
    poly = SupportPolygon.from_vertices(pts[hull.vertices])
    assume(inradius(poly) > 0.005)
    return poly


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(
    poly=polygons(),
    x0=pair,
    v0=st.lists(st.floats(-0.6, 0.6), min_size=2, max_size=2),
    dhat=st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2),
    fri=pair,
    cop=pair,
    backend=st.sampled_from(sorted(TOLERANCE_M)),
)
def test_cop_inside_any_convex_polygon(poly, x0, v0, dhat, fri, cop, backend):
    """The first CoP (and every planned CoP) lies inside the polygon: within 1e-6 m (DAQP), 1e-5 m (OSQP)."""
    win = constant_window(SMALL, poly, fri_ref=fri, dcm_ref=fri)
    plan = MPCSolver(SMALL, backend, solver="auto", time_limit_s=0.0, fast_path=True).solve(0.0, [*x0, *v0], dhat, cop, win)
    if backend == "osqp" and not plan.ok:  # ADMM may stop at max_iter: the controller falls back
        assert plan.status in ("max_iter", "inaccurate")
        return
    assert plan.ok, plan.status
    assert poly.distance_outside(plan.first_cop_m) <= TOLERANCE_M[backend]
    assert poly.distance_outside(plan.cops_m).max() <= TOLERANCE_M[backend]
    assert plan.slack_m >= 0.0
