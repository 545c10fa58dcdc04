r"""Uncertainty and Disturbance Estimator (Zhong & Rees 2004), without acceleration.

Channel model (one per channel, channels independent)::

    xdd = f(x) + b u + d(t),      a_model := f(x) + b u   (known),  d unknown.

UDE principle (paper eqs. (17)-(19)). The lumped term is
``d = xdd - a_model = s xdot - a_model``; it is estimated by passing it
through a strictly proper filter ``Gf(s) = C (sI - A)^-1 B`` of unity DC gain:
``dhat = Gf(s) d``, i.e. ``q' = A q + B d``, ``dhat = C q``.

Realisation without ``xdd`` (paper eqs. (20)-(21)). ``d`` contains ``xdd``,
so put ``eta = q - B xdot``::

    eta'  = A q + B d - B xdd = A eta + A B xdot - B a_model,
    dhat  = C eta + C B xdot.

Only the measured velocity and the model acceleration enter. First-order
filter (eq. (18), ``A = -1/tau``, ``B = 1/tau``, ``C = 1``): with
``z = -tau eta = xdot - tau dhat`` this is ``dhat = (xdot - z)/tau``,
``z' = a_model + dhat``, which integrated is paper eq. (21),
``dhat = xdot/tau - (1/tau) int (a_model + dhat) dt`` (under the paper's
control law (15)-(16) ``a_model + dhat`` is its outer-loop input ``v_x``),
and satisfies ``tau dhat' + dhat = d`` (eq. (19)) exactly.

Discretisation (:class:`DiscreteUDE`). A sampled controller holds its input
over each interval ``[t_k, t_k + T)`` (zero-order hold), so the caller knows
the model's mean acceleration ``a_k`` over it. The interval mean of the
disturbance is then known exactly at ``t_{k+1}`` from two measured
velocities::

    dbar_k = (1/T) int_{t_k}^{t_{k+1}} (xdd - a_model) dt = (v_{k+1} - v_k)/T - a_k.

The filter state is advanced with the exact zero-order-hold equivalent of
``Gf`` driven by ``dbar_k``::

    q_{k+1} = Ad q_k + Bd dbar_k,   dhat_{k+1} = C q_{k+1},
    Ad = e^{A T},   Bd = A^-1 (Ad - I) B.

This is the eq. (21) filter sampled with no approximation of the filter
itself; the only approximation is replacing ``d`` by its interval mean. The
mean has zero-mean residual ``d - dbar_k ~ d' (t - t_k - T/2)`` on each
interval, which moves ``q`` by ``-A B d' T^3/12`` per step, i.e. (summed over
the filter memory) a bias of about ``C B d' T^2/12`` at the samples: second
order in T (``k T^2/(12 tau)`` for the first-order filter and a ramp of slope
k; ``C B = 0`` for :class:`~ude.filters.SecondOrderFilter`). If the caller
passes the model acceleration at ``t_k`` instead of its interval mean, the
error becomes first order, about ``(T/2) d/dt a_model``.

For the first-order filter the update reduces to
``dhat_{k+1} = e^{-T/tau} dhat_k + (1 - e^{-T/tau}) dbar_k``.
"""

from __future__ import annotations

from math import isfinite as _isfinite
from operator import mul

import numpy as np

from ude._validation import channel_vector as _channel_vector
from ude._validation import positive_finite as _positive_finite
from ude._validation import positive_integer
from ude.exceptions import EstimatorUsageError, InvalidParameterError, NonFiniteInputError
from ude.filters import Filter

__all__ = ["ContinuousUDE", "DiscreteUDE"]


def _check_filter(filter: object) -> Filter:
    if not isinstance(filter, Filter):
        raise InvalidParameterError("filter", filter, "an instance of ude.filters.Filter")
    return filter


class ContinuousUDE:
    """Continuous-time UDE for use inside an ODE integrator.

    The estimator state is ``eta`` (see the module docstring), one row per
    channel: shape ``(n_channels, n)`` with ``n = filter.order``. Integrate
    ``derivative`` alongside the plant and read the estimate with
    ``estimate``. All methods are pure functions of their arguments.

    Args:
        filter: The UDE filter ``Gf``.
        n_channels: Number of independent channels (e.g. 2 for two axes).
    """

    def __init__(self, filter: Filter, n_channels: int = 1) -> None:
        self._filter = _check_filter(filter)
        self._n_channels = positive_integer("n_channels", n_channels)
        a, b, c = self._filter.state_space()
        self._a_t = a.T.copy()
        self._b = b[:, 0].copy()
        self._c = c[0, :].copy()
        self._ab = (a @ b)[:, 0]
        self._cb = float((c @ b)[0, 0])
        # Filter state at rest under a unit constant input: q = -A^-1 B, C q = 1.
        self._q_unit = -np.linalg.solve(a, b)[:, 0]

    @property
    def filter(self) -> Filter:
        """The UDE filter."""
        return self._filter

    @property
    def n_channels(self) -> int:
        """Number of channels."""
        return self._n_channels

    @property
    def state_shape(self) -> tuple[int, int]:
        """``(n_channels, filter.order)``."""
        return (self._n_channels, self._filter.order)

    def _state(self, state: object) -> np.ndarray:
        array = np.asarray(state, dtype=float)
        if array.size != self._n_channels * self._filter.order:
            raise InvalidParameterError(
                "state", array.shape, f"an array of {self.state_shape} (or its flattening)"
            )
        return array.reshape(self.state_shape)

    def initial_state(self, velocity: object, estimate: object = 0.0) -> np.ndarray:
        """State from which the estimate starts at ``estimate``.

        The filter starts at rest under a constant disturbance equal to
        ``estimate`` (``q = -A^-1 B estimate``), so ``estimate(state,
        velocity)`` returns ``estimate``.

        Args:
            velocity: Current velocity xdot per channel, in [unit of x]/[s].
            estimate: Initial disturbance estimate per channel, in [unit of x]/[s^2].

        Returns:
            ``eta`` of shape ``(n_channels, n)``.
        """
        v = _channel_vector("velocity", velocity, self._n_channels)
        e = _channel_vector("estimate", estimate, self._n_channels)
        return np.outer(e, self._q_unit) - np.outer(v, self._b)

    def derivative(
        self, state: object, velocity: object, model_acceleration: object
    ) -> np.ndarray:
        """``eta' = A eta + A B xdot - B a_model`` (per channel).

        Args:
            state: ``eta``, shape ``(n_channels, n)`` or flattened.
            velocity: Measured velocity xdot per channel, in [unit of x]/[s].
            model_acceleration: ``a_model = f(x) + b u`` per channel, in
                [unit of x]/[s^2] (everything in xdd except the unknown d).

        Returns:
            ``eta'`` with the shape of ``state``.

        Raises:
            InvalidParameterError: wrong shapes.
            NonFiniteInputError: NaN or infinite entries.
        """
        array = np.asarray(state, dtype=float)
        eta = self._state(array)
        v = _channel_vector("velocity", velocity, self._n_channels)
        a = _channel_vector("model_acceleration", model_acceleration, self._n_channels)
        if not np.isfinite(eta).all():
            raise NonFiniteInputError("state", state)
        eta_dot = eta @ self._a_t + np.outer(v, self._ab) - np.outer(a, self._b)
        return eta_dot.reshape(array.shape)

    def estimate(self, state: object, velocity: object) -> np.ndarray:
        """``dhat = C eta + C B xdot``, shape ``(n_channels,)``, in [unit of x]/[s^2]."""
        eta = self._state(state)
        v = _channel_vector("velocity", velocity, self._n_channels)
        return eta @ self._c + self._cb * v


class DiscreteUDE:
    """Sampled UDE for a controller with zero-order-hold input.

    Protocol, once per sample ``t_k``::

        dhat = ude.update(v_k)      # uses v_k and the acceleration held over [t_{k-1}, t_k)
        ...compute the control with dhat...
        ude.hold(a_k)               # model's mean acceleration f(x)+b u over [t_k, t_{k+1})

    after an initial ``reset(v_0)`` (and ``hold(a_0)``). The update is the
    exact zero-order-hold discretisation described in the module docstring:
    ``dbar_k = (v_{k+1} - v_k)/T - a_k``, ``q_{k+1} = Ad q_k + Bd dbar_k``,
    ``dhat_{k+1} = C q_{k+1}``. ``a_k`` should be the model's *mean*
    acceleration over the interval; passing its value at ``t_k`` instead
    costs an error of order ``(T/2) d/dt a_model``.

    Rules: ``update`` or ``hold`` before ``reset``, or ``update`` twice
    without a ``hold`` in between, raises :class:`EstimatorUsageError`;
    ``hold`` may be called again before ``update`` (the last value counts).
    A non-finite velocity or model acceleration raises
    :class:`NonFiniteInputError` and leaves the estimator exactly as it was,
    so the next valid call gives the result it would have given had the bad
    call never been made.

    Clipping: if ``estimate_bound`` is given, the *returned* estimate is
    clipped to ``+/- estimate_bound`` per channel and :attr:`clip_count`
    counts the updates in which at least one channel was clipped. The
    internal filter state is not clipped: the estimator stays linear and
    keeps tracking the true disturbance, so the output leaves saturation as
    soon as the disturbance comes back within the bound (no wind-up).

    Cost: ``hold`` + ``update`` is one (m+1) x (m+2) matrix-vector product per
    channel (m = filter order), done on plain Python floats: for the order-1
    and order-2 filters and the few channels of a balance controller that is
    cheaper than numpy's per-call overhead, and it is linear in the channels.

    Args:
        filter: The UDE filter ``Gf``.
        sample_time_s: Sample time T in [s].
        n_channels: Number of independent channels; every array is of shape
            ``(n_channels,)`` (scalars are broadcast).
        estimate_bound: Optional positive bound, scalar or per channel, in
            [unit of x]/[s^2].
    """

    def __init__(
        self,
        filter: Filter,
        sample_time_s: float,
        n_channels: int = 1,
        estimate_bound: object = None,
    ) -> None:
        self._filter = _check_filter(filter)
        self._sample_time_s = t = _positive_finite("sample_time_s", sample_time_s, "s")
        self._n_channels = n = positive_integer("n_channels", n_channels)
        if estimate_bound is None:
            self._bound = None
        else:
            try:
                bound = np.array(estimate_bound, dtype=float)
            except (TypeError, ValueError):
                bound = np.array([np.nan])
            if bound.ndim == 0:
                bound = np.full(n, float(bound))
            if bound.shape != (n,) or not (np.isfinite(bound).all() and (bound > 0).all()):
                raise InvalidParameterError(
                    "estimate_bound",
                    estimate_bound,
                    f"None or finite positive values, scalar or of shape ({n},)",
                )
            self._bound = bound
        a, b, _ = self._filter.state_space()
        ad, bd, c = self._filter.discrete_state_space(t)
        m = a.shape[0]
        self._order = m
        # One step per channel as one small matrix product on plain floats:
        #   [q_{k+1}; dhat_{k+1}] = step @ [q_k; v_{k+1} - v_k; a_k]
        # since T dbar_k = (v_{k+1} - v_k) - T a_k. Filters have order 1 or 2 and
        # controllers a few channels, so Python floats beat numpy's per-call cost.
        step = np.zeros((m + 1, m + 2))
        step[:m, :m] = ad
        step[:m, m : m + 1] = bd / t
        step[:m, m + 1 : m + 2] = -bd
        step[m, :] = c @ step[:m, :]
        self._step = step
        self._rows = [tuple(float(x) for x in row) for row in step]
        self._c = [float(x) for x in c[0, :]]
        self._q_unit = [float(x) for x in -np.linalg.solve(a, b)[:, 0]]  # filter at rest: C q_unit = 1
        self._bounds = None if self._bound is None else [float(x) for x in self._bound]
        self._q = [[0.0] * m for _ in range(n)]
        self._v_prev = [0.0] * n
        self._a = [0.0] * n
        self._estimate = [0.0] * n
        self._clip_count = 0
        self._channel_clips = [0] * n
        self._is_reset = False
        self._has_hold = False

    # ----------------------------------------------------------------- props
    @property
    def filter(self) -> Filter:
        """The UDE filter."""
        return self._filter

    @property
    def sample_time_s(self) -> float:
        """Sample time T in [s]."""
        return self._sample_time_s

    @property
    def n_channels(self) -> int:
        """Number of channels."""
        return self._n_channels

    @property
    def estimate_bound(self) -> np.ndarray | None:
        """Per-channel bound on the returned estimate, or None."""
        return None if self._bound is None else self._bound.copy()

    @property
    def clip_count(self) -> int:
        """Number of updates since ``reset`` in which the returned estimate was clipped."""
        return self._clip_count

    @property
    def channel_clip_counts(self) -> np.ndarray:
        """Per channel, the number of updates since ``reset`` in which that channel was clipped."""
        return np.array(self._channel_clips, dtype=np.int64)


    @property
    def estimate(self) -> np.ndarray:
        """Last returned estimate (after ``reset``: the reset value), shape (n_channels,)."""
        if not self._is_reset:
            raise EstimatorUsageError("DiscreteUDE.estimate read before reset()")
        return np.array(self._estimate)

    # ------------------------------------------------------------- protocol
    def reset(self, velocity: object, estimate: object = 0.0) -> None:
        """Start (or restart) at the current velocity with a given estimate.

        The filter is put at rest under a constant disturbance equal to
        ``estimate``; the next ``update`` needs a ``hold`` first. Resets
        :attr:`clip_count` to 0.

        Args:
            velocity: Current velocity v_0 per channel, in [unit of x]/[s].
            estimate: Initial estimate per channel, in [unit of x]/[s^2].
        """
        v = _channel_vector("velocity", velocity, self._n_channels)
        e = _channel_vector("estimate", estimate, self._n_channels)
        self._q = [[qu * float(ec) for qu in self._q_unit] for ec in e]
        self._v_prev = [float(x) for x in v]
        self._a = [0.0] * self._n_channels
        self._clip_count = 0
        self._channel_clips = [0] * self._n_channels
        self._has_hold = False
        self._is_reset = True
        self._store_estimate([sum(ci * qi for ci, qi in zip(self._c, q)) for q in self._q], count=False)

    def hold(self, model_acceleration: object) -> None:
        """Record the model's mean acceleration over the interval that starts now.

        Call it after the update at ``t_k`` and before the one at
        ``t_{k+1}``; calling it again replaces the value. With a zero-order
        hold the ``b u`` part is exact at ``t_k``; when ``f(x)`` varies
        appreciably over a sample, pass its predicted (or, just before
        ``update``, its measured) interval mean rather than ``f(x_k)``,
        which costs an estimation error of about ``(T/2) d/dt f``.

        Args:
            model_acceleration: ``f(x) + b u`` averaged over ``[t_k, t_k + T)``
                per channel, in [unit of x]/[s^2].
        """
        self.hold_values(self._channels("model_acceleration", model_acceleration))

    def hold_values(self, model_acceleration: list[float]) -> None:
        """:meth:`hold` for a hot loop: one plain float per channel, in a list the estimator may keep.

        The same checks as :meth:`hold` (usage, non-finite input), without the
        conversion of arrays and scalars.
        """
        if not self._is_reset:
            raise EstimatorUsageError("DiscreteUDE.hold() called before reset()")
        self._check_values("model_acceleration", model_acceleration)
        self._a = model_acceleration
        self._has_hold = True

    def _channels(self, name: str, value: object) -> list[float]:
        """``value`` as one float per channel; refuses a wrong shape or a non-finite entry."""
        arr = np.asarray(value, dtype=float)
        if arr.shape != (self._n_channels,):
            arr = _channel_vector(name, value, self._n_channels)
        return arr.tolist()

    def _check_values(self, name: str, values: list[float]) -> None:
        """Refuse anything but ``n_channels`` finite reals, before any state changes."""
        try:
            if len(values) == self._n_channels and all(map(_isfinite, values)):
                return
        except TypeError:  # not a sequence of reals
            pass
        _channel_vector(name, values, self._n_channels)  # names a non-finite entry or a wrong shape
        raise InvalidParameterError(name, values, f"a list of {self._n_channels} finite floats")

    def update(self, velocity: object) -> np.ndarray:
        """Advance one sample with the velocity measured now; return ``dhat``.

        Args:
            velocity: Velocity v_{k+1} measured now, per channel, in [unit of x]/[s].

        Returns:
            The new estimate (a new array of shape (n_channels,)), clipped if
            a bound is set.
        """
        return np.array(self.update_values(self._channels("velocity", velocity)))

    def update_values(self, velocity: list[float]) -> list[float]:
        """:meth:`update` for a hot loop: one plain float per channel in, a new list of floats out.

        The same checks and arithmetic as :meth:`update`, without the array
        conversions (which cost more than the update itself for a few channels).
        """
        if not self._has_hold:
            if not self._is_reset:
                raise EstimatorUsageError("DiscreteUDE.update() called before reset()")
            raise EstimatorUsageError(
                "DiscreteUDE.update() called twice without hold() in between"
            )
        self._check_values("velocity", velocity)
        v_prev, acc, qs = self._v_prev, self._a, self._q
        raw = []
        if self._order == 1:  # the paper's filter: two rows of three, written out
            (s00, s01, s02), (s10, s11, s12) = self._rows
            for ch in range(self._n_channels):
                q, dv, a = qs[ch][0], velocity[ch] - v_prev[ch], acc[ch]
                qs[ch] = [s00 * q + s01 * dv + s02 * a]
                raw.append(s10 * q + s11 * dv + s12 * a)
        else:
            m = self._order
            for ch in range(self._n_channels):
                z = (*qs[ch], velocity[ch] - v_prev[ch], acc[ch])
                new = [sum(map(mul, row, z)) for row in self._rows]
                qs[ch] = new[:m]
                raw.append(new[m])
        self._v_prev = list(velocity)
        self._has_hold = False
        self._store_estimate(raw)
        return list(self._estimate)

    def _store_estimate(self, raw: list[float], count: bool = True) -> None:
        if self._bounds is None:
            self._estimate = raw
            return
        clipped = False
        est = []
        for ch, (r, bound) in enumerate(zip(raw, self._bounds)):
            e = -bound if r < -bound else bound if r > bound else r
            if e != r and count:
                self._channel_clips[ch] += 1
                clipped = True
            est.append(e)
        self._estimate = est
        if clipped:
            self._clip_count += 1

    def __repr__(self) -> str:
        bound = None if self._bound is None else self._bound.tolist()
        return (
            f"DiscreteUDE(filter={self._filter!r}, sample_time_s={self._sample_time_s!r}, "
            f"n_channels={self._n_channels!r}, estimate_bound={bound!r})"
        )
