"""The horizon window: reference and support polygons at the MPC's sample times.

At control time ``t`` the MPC needs, for samples ``t_k`` (``t_0 = t``,
``t_k = t + T_0 + (k - 1) T``; ``T_0 = T`` unless the first sample is
shorter, see :mod:`fri_mpc.mpc.problem`):
the FRI reference at ``k = 0..N-1``, the DCM reference
``xi_ref = x_ref + xdot_ref / w`` at ``k = 1..N``, and the support polygon at
``k = 0..N`` as padded half-planes ``A (N+1, R, 2)``, ``b (N+1, R)`` with the
CoP reserve of each (the problem's reserve, capped at half the polygon's
inradius so that the tightened polygon is never empty;
:func:`~fri_mpc.mpc.polygons.polygon_table`).

Sampling the reference and the schedule afresh every control step costs more
than the rest of the MPC step. When the control times lie on a lattice
``j dt`` and ``T`` is a multiple of ``dt`` (the usual case), every sample time
is on that lattice too; the window then reads strided views of a block of
lattice samples computed once per block (exactly the same values). Off the
lattice, the window samples directly.
"""

from __future__ import annotations

import numpy as np

from ..reference import Reference
from ..support import SupportPolygon, SupportSchedule
from .polygons import padded_halfplanes, polygon_table

_LATTICE_TOL_S = 1e-9


class Window:
    """One horizon window (arrays may be views; do not modify).

    Attributes
    ----------
    fri_ref_m:
        ``(N, 2)`` FRI reference at samples ``0..N-1``, in [m].
    dcm_ref_m:
        ``(N, 2)`` DCM reference at samples ``1..N``, in [m].
    poly_A, poly_b:
        ``(N+1, R, 2)`` and ``(N+1, R)`` padded half-planes of samples ``0..N``.
    poly_token:
        Equal exactly when the polygon window is.
    uniform:
        All samples share the normals ``A`` (one polygon).
    current_polygon:
        The polygon in force at sample 0.
    reserve_m:
        ``(N+1,)`` CoP reserve of each sample's polygon, in [m].

    From a :class:`HorizonWindow` it also carries what the QP derives from
    the polygons, read off per-polygon tables instead of being recomputed
    when the window changes: :attr:`poly_b_used` (``b`` as the QP uses it,
    tightened by the reserve on samples ``1..N-1``), :attr:`padded` (the
    padding rows) and :attr:`sample_ids` (which polygon each sample has);
    ``None`` on a window built by hand.

    On the control lattice the FRI reference is held as its sample 0 and a
    strided view of samples ``1..N-1`` (:attr:`fri_head_m`,
    :attr:`fri_tail_m`): the MPC copies the two into its parameters, and the
    joined ``(N, 2)`` array is built only when :attr:`fri_ref_m` is read.
    """

    __slots__ = ("_fri", "fri_head_m", "fri_tail_m", "dcm_ref_m", "poly_A", "poly_b", "poly_token", "uniform",
                 "current_polygon", "reserve_m", "poly_b_used", "padded", "sample_ids")

    def __init__(self, fri_ref_m, dcm_ref_m, poly_A, poly_b, poly_token, uniform, current_polygon, reserve_m,
                 fri_tail_m=None, derived=None) -> None:
        if fri_tail_m is None:  # the whole (N, 2) reference
            self._fri = fri_ref_m
            self.fri_head_m, self.fri_tail_m = fri_ref_m[0], fri_ref_m[1:]
        else:  # sample 0 (2,) and samples 1..N-1 (N-1, 2)
            self._fri = None
            self.fri_head_m, self.fri_tail_m = fri_ref_m, fri_tail_m
        self.dcm_ref_m = dcm_ref_m
        self.poly_A, self.poly_b, self.poly_token = poly_A, poly_b, poly_token
        self.uniform, self.current_polygon, self.reserve_m = uniform, current_polygon, reserve_m
        self.poly_b_used, self.padded, self.sample_ids = derived if derived is not None else (None, None, None)

    @property
    def fri_ref_m(self) -> np.ndarray:
        """``(N, 2)`` FRI reference at samples ``0..N-1``, in [m]."""
        if self._fri is None:
            self._fri = np.concatenate([self.fri_head_m[None], self.fri_tail_m])
        return self._fri


class HorizonWindow:
    """Samples the reference and the support schedule over the MPC horizon.

    Parameters
    ----------
    reference, support:
        What to track and where the CoP may act.
    omega:
        ``w`` of the controller's model, in [1/s] (for the DCM reference).
    horizon, period_s:
        ``N`` samples of ``T`` [s].
    control_period_s:
        The lattice of the control times, in [s].
    rows:
        ``R``, padded rows per polygon.
    reserve_m:
        The problem's CoP reserve, in [m] (capped per polygon; 0 for none).
    block_s:
        How far the cached reference reaches beyond the horizon, in [s]: the
        cache is refilled every ``block_s``, keeping what it already holds
        and sampling only the new ``block_s`` (see :meth:`_fill_block`).
    first_period_s:
        ``T_0``, duration of sample 0, in [s] (``None``: ``T``).
    polygons:
        False for a reference-only window (the polygon fields are then
        ``None``).
    """

    def __init__(
        self,
        reference: Reference,
        support: SupportSchedule,
        omega: float,
        horizon: int,
        period_s: float,
        control_period_s: float,
        rows: int,
        reserve_m: float,
        block_s: float = 0.05,
        polygons: bool = True,
        first_period_s: float | None = None,
    ) -> None:
        self.reference, self.support = reference, support
        self.omega, self.N, self.T, self.rows = float(omega), int(horizon), float(period_s), int(rows)
        self.dt = float(control_period_s)
        self._reserve = float(reserve_m)
        self.T0 = float(first_period_s) if first_period_s else self.T
        #: start of samples 0..N after the present, in [s]
        self.offsets_s = np.concatenate([[0.0], self.T0 + self.T * np.arange(self.N)])

        def lattice(ratio: float) -> int:
            return int(round(ratio)) if abs(ratio - round(ratio)) < 1e-9 * max(1.0, ratio) and round(ratio) >= 1 else 0

        self.stride = lattice(self.T / self.dt)
        first = lattice(self.T0 / self.dt)
        if first == 0:
            self.stride = 0
        #: lattice offsets of samples 0..N (when the sample times lie on the control lattice)
        self._offsets = np.concatenate([[0], first + self.stride * np.arange(self.N)]) if self.stride else None
        self._first = first
        self._idx = np.empty(self.N + 1, dtype=np.int64)  # lattice indices of samples 0..N, relative to the block
        self._last_poly = (None, None)  # (ids token, polygon part of the window) of the last lattice window
        self._block_len = max(int(round(block_s / self.dt)), 1)
        self._j0 = None  # lattice index of the first cached sample
        self._ids_stale = False  # the schedule changed since the cached polygon ids were read
        self._polys: list[SupportPolygon] = []
        self._poly_ids: dict[bytes, int] = {}
        self._table_A = np.zeros((0, self.rows, 2))
        self._table_b = np.zeros((0, self.rows))
        self._table_r = np.zeros(0)
        self._table_bt = np.zeros((0, self.rows))  # b tightened by the polygon's reserve on its real rows
        self._table_pad = np.zeros((0, self.rows), dtype=bool)  # padding rows
        self._polygons = bool(polygons)
        self._constant = support.is_constant or not self._polygons
        if not self._polygons:  # references only (e.g. the preview controller)
            self._const_part = self._polygon_part(None, 0)
            self._polys = [None]
        elif not self._constant:
            # intern every polygon of the schedule now: a new polygon costs an LP (its
            # inradius, for the reserve cap; 1.6 ms), which in the loop made the block
            # refill of a walk take 5.7 ms once a second (the soak's p99.9)
            for polygon in support.known_polygons():
                self._intern(polygon)
        if self._polygons and self._constant:
            self._intern(support.polygon_at(0.0))
            ids = np.zeros(self.N + 1, dtype=np.int64)
            self._const_part = self._polygon_part(ids, 0)

    # -- polygons ----------------------------------------------------------

    def _intern(self, polygon: SupportPolygon) -> int:
        key = polygon.vertices_m.tobytes()
        i = self._poly_ids.get(key)
        if i is None:
            A, b = padded_halfplanes(polygon, self.rows)
            i = len(self._polys)
            self._polys.append(polygon)
            self._poly_ids[key] = i
            self._table_A = np.concatenate([self._table_A, A[None]])
            self._table_b = np.concatenate([self._table_b, b[None]])
            reserve, tightened, padded = polygon_table(A[None], b[None], self._reserve)
            self._table_r = np.append(self._table_r, reserve)
            self._table_bt = np.concatenate([self._table_bt, tightened])
            self._table_pad = np.concatenate([self._table_pad, padded])
        return i

    def _intern_all(self, polygons) -> np.ndarray:
        """Ids of a sequence of polygons; a run of the same object is interned once.

        A schedule returns the same polygon object for every time of a support
        phase, so this costs one lookup per phase instead of one per sample
        (interning 2000 samples one by one took 5.7 ms once per cached block,
        the soak's 99.9th percentile).
        """
        ids = np.empty(len(polygons), dtype=np.int64)
        last, last_id = None, -1
        for i, p in enumerate(polygons):
            if p is not last:
                last, last_id = p, self._intern(p)
            ids[i] = last_id
        return ids

    def _window(self, fri, dcm, ids: np.ndarray) -> Window:
        token = ids.tobytes()
        return self._assemble(fri, None, dcm, token, self._polygon_part(ids, token))

    # -- sampling ----------------------------------------------------------

    def _direct(self, t: float) -> Window:
        times = t + self.offsets_s
        ref = self.reference.sample(times)
        dcm = ref.com_m + ref.com_velocity_mps / self.omega
        if self._constant:
            return self._assemble(ref.fri_m[:-1], None, dcm[1:], 0, self._const_part)
        ids = self._intern_all(self.support.polygons_over(times))
        return self._window(ref.fri_m[:-1], dcm[1:], ids)

    def _fill_block(self, j: int) -> None:
        """Cache the lattice samples ``j .. j + block + horizon``.

        A block that starts inside the cached one keeps the overlap (copied
        into new arrays: windows handed out earlier are views of the old ones
        and stay valid) and samples only its new tail, ``block_s`` of
        reference. Sampling the whole block (block plus the 1 s horizon: 2000
        samples of a walk) took 0.73 ms every 1000 steps, the soak's largest
        source of steps over 0.5 ms; 50 new samples every 50 steps take about
        50 us (0.025 s blocks cost more in total, 0.5 s ones 0.3 ms each). The
        samples are the same either way (the reference is a function of time,
        and ``(j + k) dt`` the same float).
        """
        n = self._block_len + int(self._offsets[-1]) + 1
        keep = n - (j - self._j0) if self._j0 is not None and 0 < j - self._j0 < n else 0
        times = (j + keep + np.arange(n - keep)) * self.dt
        ref = self.reference.sample(times)
        dcm = ref.com_m + ref.com_velocity_mps / self.omega
        ids = None
        if not self._constant:
            if keep and self._ids_stale:  # the schedule changed: the kept samples' polygons are read again too
                ids = self._intern_all(self.support.polygons_over((j + np.arange(n)) * self.dt))
            else:
                new = self._intern_all(self.support.polygons_over(times))
                ids = np.concatenate([self._ids[n - keep :], new]) if keep else new
        # a constant support has no polygons to read again: its block is fresh too (left stale, every step refilled
        # the whole block, 1027 reference samples, about half of an MPC step's cost)
        self._ids_stale = False
        if keep:
            self._fri = np.concatenate([self._fri[n - keep :], ref.fri_m])
            self._dcm = np.concatenate([self._dcm[n - keep :], dcm])
        else:
            self._fri, self._dcm = ref.fri_m, dcm
        if ids is not None:
            self._ids = ids
        self._j0 = j

    def invalidate(self) -> None:
        """Forget the cached polygons: the support schedule has changed (a footstep was commanded).

        The cached reference stays (it is a function of time alone); the next
        :meth:`at` refills the block from its time, keeping the reference
        samples it already holds and reading every sample's polygon from the
        schedule again. The same window as after forgetting the whole block
        (the times ``(j + k) dt`` are the same floats), without sampling the
        reference afresh (about 0.2 ms of a touchdown step on the G1).
        """
        self._ids_stale = True

    def at(self, time_s: float) -> Window:
        """The window that starts at ``time_s``.

        On the lattice: the references are views into the cached block (no
        copy; :class:`Window`), and the polygon part (stacked half-planes,
        token, reserve) is reused as long as the ids of the samples' polygons
        are those of the previous window, so a step without a polygon change
        costs a few slice operations.
        """
        t = float(time_s)
        if self.stride == 0:
            return self._direct(t)
        j = int(round(t / self.dt))
        if abs(t - j * self.dt) > _LATTICE_TOL_S or j < 0:
            return self._direct(t)
        if self._j0 is None or self._ids_stale or not (0 <= j - self._j0 < self._block_len):
            self._fill_block(j)
        b = j - self._j0
        N, s, f = self.N, self.stride, self._first
        # samples 0..N sit at b + [0, f, f + s, .., f + (N - 1) s] of the block
        dcm = self._dcm[b + f : b + f + (N - 1) * s + 1 : s]
        fri_head, fri_tail = self._fri[b], self._fri[b + f : b + f + (N - 2) * s + 1 : s]
        if self._constant:
            return self._assemble(fri_head, fri_tail, dcm, 0, self._const_part)
        idx = np.add(self._offsets, b, out=self._idx)
        ids = self._ids.take(idx)
        token = ids.tobytes()
        last_token, part = self._last_poly
        if token != last_token:
            part = self._polygon_part(ids, token)
            self._last_poly = (token, part)
        return self._assemble(fri_head, fri_tail, dcm, token, part)

    @staticmethod
    def _assemble(fri, fri_tail, dcm, token, part) -> Window:
        A, B, uniform, cur, reserve, derived = part
        return Window(fri, dcm, A, B, token, uniform, cur, reserve, fri_tail, derived)

    def _polygon_part(self, ids: np.ndarray, token) -> tuple:
        """The polygon fields of the window whose samples have polygons ``ids`` (``(N+1,)``), from the tables."""
        if not self._polygons:
            return None, None, True, None, None, None
        uniform = bool(np.all(ids == ids[0]))
        cur = self._polys[int(ids[0])]
        A, b = self._table_A[ids], self._table_b[ids]
        used = self._table_bt[ids]  # samples 1..N-1 keep the reserve; 0 (applied now) and N (terminal) do not
        used[0], used[-1] = b[0], b[-1]
        padded = self._table_pad[ids].ravel()
        for a in (A, b, used, padded):
            a.setflags(write=False)  # shared by every window with these polygons and by the QP
        return A, b, uniform, cur, self._table_r[ids], (used, padded, ids)
