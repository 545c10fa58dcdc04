"""Walking reference: footstep plans, support phases, and the bounded LIPM CoM."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from sim_helpers import nao_walk

from fri_mpc.config import PlantSettings
from fri_mpc.errors import ParameterError
from fri_mpc.model import LIPMParameters
from fri_mpc.walking import Footstep, FootstepPlan, WalkingReference, WalkingSchedule

NAO = LIPMParameters.from_settings(PlantSettings())
W, W2 = NAO.omega, NAO.omega2
STRAIGHT = nao_walk()
TURNING = nao_walk("walk_turn")
PLANS = {"straight": STRAIGHT, "turning": TURNING}
REFS = {name: WalkingReference(NAO, plan) for name, plan in PLANS.items()}
# NAO sole x in [-0.047, 0.110], y in [-0.038, 0.050] m: centroid (0.0315, 0.006), 0.044 m from both long edges
SOLE_HALF_WIDTH_M = 0.044
EPS = np.finfo(float).eps


def _grid(plan, n=30001):
    return np.linspace(-0.5, plan.duration_s + 1.0, n)


# -- footsteps and phases ------------------------------------------------------


@pytest.mark.parametrize("name", PLANS)
def test_phases_alternate_and_times_add_up(name):
    """DSP, SSP, ..., SSP, DSP (2n + 1 phases), contiguous, total 0.5 + n 0.4 + (n - 1) 0.1 + 0.5 s."""
    plan = PLANS[name]
    n = plan.n_steps
    assert n == 10
    kinds = [ph.kind for ph in plan.phases]
    assert kinds == ["double"] + ["single", "double"] * n
    assert [ph.index for ph in plan.phases] == list(range(2 * n + 1))
    assert plan.phases[0].start_s == 0.0
    for a, b in zip(plan.phases[:-1], plan.phases[1:]):
        assert b.start_s == pytest.approx(a.end_s, abs=1e-15)
    assert plan.duration_s == pytest.approx(0.5 + n * 0.4 + (n - 1) * 0.1 + 0.5, abs=1e-12)
    durations = [ph.duration_s for ph in plan.phases]
    np.testing.assert_allclose(durations, [0.5] + [0.4, 0.1] * (n - 1) + [0.4, 0.5], atol=1e-12)
    np.testing.assert_allclose(plan.switch_times_s, [0.5 + 0.5 * k for k in range(n)], atol=1e-12)


@pytest.mark.parametrize("name", PLANS)
def test_stance_feet_are_the_planned_ones_and_sides_alternate(name):
    """SSP k stands on footstep k; DSP k on footsteps k, k + 1; the first swing foot is the right one."""
    plan = PLANS[name]
    f = plan.footsteps
    assert [s.side for s in f] == ["right", "left"] * 6
    for ph in plan.phases:
        k = (ph.index + 1) // 2
        if ph.kind == "single":
            assert ph.stance is f[k]
        else:
            assert ph.feet == (f[ph.index // 2], f[ph.index // 2 + 1])
        mid = 0.5 * (ph.start_s + ph.end_s)
        assert plan.phase_at(mid) is ph
        assert plan.phase_at(ph.start_s) is ph  # intervals are [start, end)
    assert plan.phase_at(-1.0) is plan.phases[0]
    assert plan.phase_at(plan.duration_s + 5.0) is plan.phases[-1]
    with pytest.raises(ValueError):
        plan.phases[0].stance  # noqa: B018


def test_straight_feet_positions():
    """Step k lands k * 0.04 m ahead of the start, +-0.05 m aside; ankles 0.0315 m behind the sole centroid."""
    f = STRAIGHT.footsteps
    x = np.array([s.position_m[0] for s in f])
    y = np.array([s.position_m[1] for s in f])
    np.testing.assert_allclose(x, -0.0315 + 0.04 * np.array([0, 0] + list(range(1, 11))), atol=1e-15)
    np.testing.assert_allclose(y, [-0.05, 0.05] * 6, atol=1e-15)
    assert all(s.yaw_rad == 0.0 for s in f)
    np.testing.assert_allclose(STRAIGHT.initial_com_m(), [0.0, 0.0], atol=1e-16)


def test_turning_feet_have_the_planned_yaws_and_lie_on_the_arc():
    """Step k is yawed k * 0.15 rad; the ankles lie at r -+ 0.05 m from the turn centre, r = L / (2 sin(dth / 2))."""
    f = TURNING.footsteps
    yaw = np.array([s.yaw_rad for s in f])
    np.testing.assert_allclose(yaw, [0.0, 0.0] + [0.15 * k for k in range(1, 11)], atol=1e-14)
    r = 0.04 / (2 * math.sin(0.075))
    mid0 = np.array([-0.0315, 0.0])  # initial ankle midpoint, heading 0; a left turn: centre on the left
    centre = mid0 + np.array([0.0, r])
    for s in f:
        expected = r - 0.05 if s.side == "left" else r + 0.05
        assert np.hypot(*(np.asarray(s.position_m) - centre)) == pytest.approx(expected, abs=1e-12)


def test_foot_reference_point_is_the_sole_centroid_strictly_inside():
    """The FRI point of a foot is its sole's centroid: (0.0315, +-0.006) m about the ankle, 0.044 m inside."""
    for side, y in (("left", 0.006), ("right", -0.006)):
        s = Footstep((0.0, 0.0), 0.0, side)
        np.testing.assert_allclose(s.centre_m, [0.0315, y], atol=1e-15)
    for s in TURNING.footsteps:
        assert s.sole().signed_margin(s.centre_m) == pytest.approx(-SOLE_HALF_WIDTH_M, abs=1e-12)


# -- polygons ------------------------------------------------------------------


@pytest.mark.parametrize("name", PLANS)
def test_double_support_hull_contains_both_soles(name):
    """Each DSP polygon contains every vertex of both soles; each SSP polygon is the stance sole itself."""
    plan = PLANS[name]
    sched = WalkingSchedule(plan)
    for ph, poly in zip(plan.phases, sched.phase_polygons):
        for foot in ph.feet:
            assert np.all(poly.contains(foot.sole().vertices_m, tol_m=1e-12))
        if ph.kind == "single":
            np.testing.assert_array_equal(poly.vertices_m, ph.stance.sole().vertices_m)
        else:  # strictly larger than either sole
            assert poly.vertices_m.shape[0] >= 4
            assert not np.all(ph.feet[0].sole().contains(poly.vertices_m, tol_m=1e-9))


def test_rotated_soles_and_hulls_couple_x_and_y():
    """Yawed soles (turning, from the first step on) and staggered-feet hulls have a normal along neither x nor y."""
    def coupled(poly):
        return bool(np.any(np.min(np.abs(poly.A), axis=1) > 1e-3))

    def polygons(plan, kind):
        sched = WalkingSchedule(plan)
        return [(ph, p) for ph, p in zip(plan.phases, sched.phase_polygons) if ph.kind == kind]

    for ph, poly in polygons(TURNING, "single"):
        assert coupled(poly) == (ph.stance.yaw_rad != 0.0)  # SSP_1 stands on the initial, unyawed foot
    assert all(not coupled(p) for _, p in polygons(STRAIGHT, "single"))  # straight soles are axis-aligned boxes
    # straight double support between steps: feet 0.04 m apart along x, the hull has diagonal edges
    assert all(coupled(p) for ph, p in polygons(STRAIGHT, "double") if ph.index > 0)
    assert not coupled(WalkingSchedule(STRAIGHT).phase_polygons[0])  # side by side: a box


def test_schedule_looks_up_cached_polygons():
    """polygon_at and polygons_over return the same cached objects: both feet before and after the walk."""
    sched = WalkingSchedule(TURNING)
    assert not sched.is_constant
    times = _grid(TURNING, 2001)
    over = sched.polygons_over(times)
    assert all(a is sched.polygon_at(float(t)) for a, t in zip(over, times))
    assert len({id(p) for p in over}) == len(TURNING.phases)
    assert sched.polygon_at(-1.0) is sched.phase_polygons[0]
    assert sched.polygon_at(1e3) is sched.phase_polygons[-1]


@pytest.mark.parametrize("name", PLANS)
def test_fri_reference_inside_the_polygon_of_its_phase(name):
    """Dense samples over the whole walk: the FRI is >= 0.044 m (the sole half-width) inside its polygon."""
    ref = REFS[name]
    sched = WalkingSchedule(ref.plan)
    t = _grid(ref.plan)
    fri = ref.sample(t).fri_m
    margins = np.array([p.signed_margin(q) for p, q in zip(sched.polygons_over(t), fri)])
    # single support holds the centroid, exactly 0.044 m in; double support is farther in
    assert margins.max() == pytest.approx(-SOLE_HALF_WIDTH_M, abs=1e-9)
    # the gait-initiation CoP shift is inside the initial feet as well
    assert sched.phase_polygons[0].signed_margin(ref.initiation_point_m) < -SOLE_HALF_WIDTH_M


# -- the LIPM CoM --------------------------------------------------------------


@pytest.mark.parametrize("name", PLANS)
def test_lipm_holds_to_round_off(name):
    """acc = w2 (com - fri) and fri = com - acc / w2 (eq. 9) within a few eps of |com| w2."""
    ref = REFS[name]
    s = ref.sample(_grid(ref.plan))
    scale = np.max(np.abs(s.com_m))
    np.testing.assert_allclose(s.com_acceleration_mps2, W2 * (s.com_m - s.fri_m), rtol=0, atol=8 * EPS * scale * W2)
    np.testing.assert_allclose(s.fri_m, s.com_m - s.com_acceleration_mps2 / W2, rtol=0, atol=8 * EPS * scale)
    np.testing.assert_array_equal(s.fri_m, ref.fri_reference(_grid(ref.plan)))
    s07 = ref.sample(0.7)
    np.testing.assert_allclose(ref.dcm(0.7), s07.com_m + s07.com_velocity_mps / W, rtol=0, atol=4 * EPS)


@pytest.mark.parametrize("name", PLANS)
def test_derivatives_match_finite_differences(name):
    """Central differences (h = 1e-4 s, away from knots): error <= h^2/6 max|third derivative| + round-off."""
    ref = REFS[name]
    h = 1e-4
    knots, _ = ref.fri_knots()
    t = np.linspace(-0.2, ref.plan.duration_s + 0.5, 4001)
    t = t[np.min(np.abs(t[:, None] - knots[None, :]), axis=1) > 2 * h]
    s, sp, sm = ref.sample(t), ref.sample(t + h), ref.sample(t - h)
    # x''' = w2 (x' - p'), |p'| <= the largest knot slope; vel''' = w2 x'' between knots
    kt, kp = ref.fri_knots()
    max_slope = np.max(np.abs(np.diff(kp, axis=0) / np.diff(kt)[:, None]))
    bound_com = h**2 / 6 * W2 * (np.max(np.abs(s.com_velocity_mps)) + max_slope)
    bound_vel = h**2 / 6 * W2 * np.max(np.abs(s.com_acceleration_mps2))
    roundoff = 4 * EPS * np.max(np.abs(s.com_m)) / h
    dcom = (sp.com_m - sm.com_m) / (2 * h)
    dvel = (sp.com_velocity_mps - sm.com_velocity_mps) / (2 * h)
    np.testing.assert_allclose(dcom, s.com_velocity_mps, rtol=0, atol=bound_com + roundoff)
    np.testing.assert_allclose(dvel, s.com_acceleration_mps2, rtol=0, atol=1.01 * bound_vel + W * roundoff)


@pytest.mark.parametrize("name", PLANS)
def test_com_and_velocity_continuous_across_phase_boundaries(name):
    """At every knot, com and vel 1e-9 s either side differ by <= 2e-9 s times the next derivative's bound."""
    ref = REFS[name]
    knots, _ = ref.fri_knots()
    d = 1e-9
    a, b = ref.sample(knots - d), ref.sample(knots + d)
    vmax = np.max(np.abs(ref.sample(_grid(ref.plan)).com_velocity_mps))
    amax = np.max(np.abs(ref.sample(_grid(ref.plan)).com_acceleration_mps2))
    np.testing.assert_allclose(b.com_m, a.com_m, rtol=0, atol=2 * d * vmax * 1.01 + 1e-15)
    np.testing.assert_allclose(b.com_velocity_mps, a.com_velocity_mps, rtol=0, atol=2 * d * amax * 1.01 + 1e-15)


@pytest.mark.parametrize("name", PLANS)
def test_starts_at_rest_and_settles_at_the_final_point(name):
    """At rest at the start for t <= 0; after the end com - p_final decays exactly like e^{-w (t - T)}."""
    ref = REFS[name]
    T = ref.plan.duration_s
    for t0 in (-2.0, 0.0):
        s0 = ref.sample(t0)
        np.testing.assert_allclose(s0.com_m, ref.initial_com_m, atol=1e-15)
        np.testing.assert_allclose(s0.com_velocity_mps, 0.0, atol=1e-15)
        np.testing.assert_allclose(ref.dcm(t0), ref.initial_com_m, atol=1e-15)
    np.testing.assert_allclose(ref.initial_com_m, ref.plan.initial_com_m(), atol=1e-16)
    end, later = ref.sample(T), ref.sample(T + 3.0)
    np.testing.assert_allclose(later.com_m - ref.final_fri_m, (end.com_m - ref.final_fri_m) * math.exp(-3 * W),
                               rtol=1e-9, atol=1e-16)
    assert np.max(np.abs(later.com_m - ref.final_fri_m)) < 1e-8
    np.testing.assert_allclose(ref.dcm(T + 0.1), ref.final_fri_m, atol=1e-15)
    # bounded: the CoM never strays farther than one step width from the FRI path
    s = ref.sample(_grid(ref.plan))
    assert np.max(np.abs(s.com_m - s.fri_m)) < 0.10


@pytest.mark.parametrize("name", PLANS)
def test_independent_route_with_solve_ivp(name):
    """solve_ivp: xi' = w (xi - p) backward from xi = p_final (stable), then x' = -w (x - xi) forward from rest."""
    ref = REFS[name]
    knots, _ = ref.fri_knots()
    end = knots[-1] + 4.0  # xi = p_final from the last knot on; start beyond it anyway
    edges = np.concatenate([[end], knots[::-1]])
    kw = dict(method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    xi_pieces = []
    xi = ref.final_fri_m
    for t1, t0 in zip(edges[:-1], edges[1:]):  # piece by piece: p is smooth inside each
        sol = solve_ivp(lambda t, y: W * (y - ref.fri_reference(t)), (t1, t0), xi, **kw)
        xi_pieces.append((t0, t1, sol.sol))
        xi = sol.y[:, -1]
    # the bounded DCM at t = 0 is the start point: the CoM can start at rest there
    np.testing.assert_allclose(xi, ref.initial_com_m, atol=1e-10)

    def xi_of(t):
        return next(f(t) for a, b, f in xi_pieces if a <= t <= b)

    x = ref.initial_com_m
    t_check, x_check = [], []
    for t0, t1 in zip(knots[:-1], knots[1:]):
        sol = solve_ivp(lambda t, y: -W * (y - xi_of(t)), (t0, t1), x, **kw)
        x = sol.y[:, -1]
        t_check.append(t1)
        x_check.append(x)
    s = ref.sample(np.array(t_check))
    np.testing.assert_allclose(s.com_m, np.array(x_check), rtol=0, atol=1e-9)
    np.testing.assert_allclose(ref.dcm(knots), np.array([xi_of(t) for t in knots]), rtol=0, atol=1e-10)


def test_full_lipm_backward_integration_is_not_a_route():
    """Backward, the LIPM's convergent mode grows like e^{w t}: a 1e-9 m end error becomes 8.2 mm after 3 s."""
    ref = REFS["straight"]
    t1 = ref.plan.duration_s
    s1 = ref.sample(t1)
    y1 = np.concatenate([s1.com_m + 1e-9, s1.com_velocity_mps])

    def f(t, y):
        return np.concatenate([y[2:], W2 * (y[:2] - ref.fri_reference(t))])

    sol = solve_ivp(f, (t1, t1 - 3.0), y1, method="DOP853", rtol=1e-12, atol=1e-14, max_step=0.01)
    err = sol.y[:2, -1] - ref.sample(t1 - 3.0).com_m
    # a position offset splits equally between both modes: 0.5e-9 e^{3 w} = 8.2 mm
    np.testing.assert_allclose(err, 0.5e-9 * math.exp(3 * W), rtol=0.01)


# -- validation ----------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs,key",
    [
        ({"n_steps": 0}, "reference.n_steps"),
        ({"n_steps": 2.0}, "reference.n_steps"),
        ({"n_steps": True}, "reference.n_steps"),
        ({"step_length_m": 0.09}, "reference.step_length_m"),
        ({"step_length_m": float("nan")}, "reference.step_length_m"),
        ({"step_width_m": 0.06}, "reference.step_width_m"),
        ({"step_width_m": 0.25}, "reference.step_width_m"),
        ({"turn_per_step_rad": 0.6}, "reference.turn_per_step_rad"),
        ({"turn_per_step_rad": "0.1"}, "reference.turn_per_step_rad"),
        ({"single_support_s": 0.0}, "reference.single_support_s"),
        ({"double_support_s": -0.1}, "reference.double_support_s"),
        ({"double_support_s": float("inf")}, "reference.double_support_s"),
        ({"initial_double_support_s": 0.0}, "reference.initial_double_support_s"),
        ({"final_double_support_s": 11.0}, "reference.final_double_support_s"),
        ({"first_swing": "middle"}, "reference.first_swing"),
        ({"start_m": (0.0, float("nan"))}, "reference.start_m"),
        # turning in place by 0.5 rad with ankles 0.08 m apart: the toes of the two soles collide
        ({"step_length_m": 0.0, "step_width_m": 0.08, "turn_per_step_rad": 0.5}, "reference.turn_per_step_rad"),
    ],
)
def test_bad_plan_values_name_the_key(kwargs, key):
    """A bad walk parameter raises ParameterError (a ValueError) naming its reference.* key."""
    with pytest.raises(ParameterError) as exc:
        nao_walk("walk_turn", **kwargs)
    assert exc.value.name == key
    assert isinstance(exc.value, ValueError)


def test_bad_footsteps_name_the_key():
    """Footstep fields and a plan whose sides do not alternate or whose soles overlap are refused by name."""
    for kwargs, key in (
        ({"position_m": (0.0, float("nan"))}, "footstep.position_m"),
        ({"position_m": (0.0,)}, "footstep.position_m"),
        ({"position_m": (0.0, 0.0), "yaw_rad": float("inf")}, "footstep.yaw_rad"),
        ({"position_m": (0.0, 0.0), "side": "middle"}, "footstep.side"),
    ):
        with pytest.raises(ParameterError) as exc:
            Footstep(**kwargs)
        assert exc.value.name == key
    right, left = Footstep((0.0, -0.05), 0.0, "right"), Footstep((0.0, 0.05), 0.0, "left")
    for steps in ((right, left), (right, left, left), (right, left, Footstep((0.0, 0.04), 0.0, "right"))):
        with pytest.raises(ParameterError) as exc:
            FootstepPlan(steps, 0.4, 0.1, 0.5, 0.5)
        assert exc.value.name == "reference.footsteps"


def test_too_short_initial_double_support_is_refused():
    """0.05 s is too short to start the CoM from rest with the CoP on the feet; 0.5 s needs only 0.017 m of shift."""
    with pytest.raises(ParameterError) as exc:
        WalkingReference(NAO, nao_walk(initial_double_support_s=0.05))
    assert exc.value.name == "reference.initial_double_support_s"
    shift = REFS["straight"].initiation_point_m - REFS["straight"].initial_com_m
    assert shift[1] == pytest.approx(-0.0174, abs=5e-4)  # towards the right (swing) foot
    assert abs(shift[0]) < 1e-3


def test_reference_is_vectorised_like_paper_reference():
    """sample(t): t of shape (n,) gives (n, 2) arrays, a scalar gives (2,), any shape broadcasts."""
    ref = REFS["turning"]
    assert ref.sample(np.linspace(0, 1, 7)).com_m.shape == (7, 2)
    assert ref.sample(0.3).fri_m.shape == (2,)
    grid = np.linspace(0, 3, 12).reshape(3, 4)
    s = ref.sample(grid)
    assert s.com_velocity_mps.shape == (3, 4, 2)
    np.testing.assert_array_equal(s.com_m[1, 2], ref.sample(grid[1, 2]).com_m)


def test_the_plans_bounds_are_the_settings_ranges():
    """One rule in one place: each bound of the generated walks is the range of its [reference] key, so a value
    the settings accept the plan accepts, and the one just beyond is refused by both."""
    import fri_mpc.walking as walking
    from fri_mpc.config.settings import ReferenceSettings, field_spec

    spec = lambda name: field_spec(ReferenceSettings, name)  # noqa: E731
    assert walking.MAX_STEPS == spec("n_steps").high
    # the NAO's step length and width lie inside the [reference] ranges, which admit a larger robot's feet too
    assert spec("step_length_m").low <= -walking.MAX_STEP_LENGTH_M < walking.MAX_STEP_LENGTH_M <= spec("step_length_m").high
    assert spec("step_width_m").low <= walking.STEP_WIDTH_RANGE_M[0] < walking.STEP_WIDTH_RANGE_M[1] <= spec("step_width_m").high
    assert walking.MAX_TURN_PER_STEP_RAD == spec("turn_per_step_rad").high == -spec("turn_per_step_rad").low
    for name in ("single_support_s", "double_support_s", "initial_double_support_s", "final_double_support_s"):
        assert walking.MAX_PHASE_S == spec(name).high
    nao_walk(step_length_m=walking.MAX_STEP_LENGTH_M)
    with pytest.raises(ParameterError, match="reference.step_length_m"):
        nao_walk(step_length_m=walking.MAX_STEP_LENGTH_M + 1e-3)
