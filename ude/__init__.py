"""ude: Uncertainty and Disturbance Estimator (Zhong & Rees 2004), numpy only.

For any second-order channel ``xdd = f(x) + b u + d(t)`` with known model
acceleration ``a_model = f(x) + b u`` and unknown ``d``, the UDE estimates
``dhat = Gf(s) d`` from the measured velocity alone (no acceleration sensor),
for a choice of strictly proper, unity-DC-gain filters ``Gf``:

* :mod:`ude.filters` -- :class:`FirstOrderFilter` ``1/(1 + tau s)``,
  :class:`SecondOrderFilter`, :class:`DoubleZeroErrorFilter`
  ``(1 + 2 tau s)/(1 + tau s)^2`` (zero steady error on ramps), the registry
  :data:`FILTERS` and :func:`make_filter`;
* :mod:`ude.estimator` -- :class:`ContinuousUDE` (for ODE integrators) and
  :class:`DiscreteUDE` (sampled controller, exact zero-order-hold
  discretisation; ``update``/``hold`` take arrays or scalars, and
  ``update_values``/``hold_values`` the same on a list of floats, for a
  control loop where numpy's per-call cost would exceed the update's);
* :mod:`ude.exceptions` -- the exceptions raised.

Example: a 2 kg mass pushed by an unknown 0.6 N force, 1 kHz loop::

    >>> from ude import DiscreteUDE, FirstOrderFilter
    >>> mass_kg, sample_time_s, velocity_mps = 2.0, 1e-3, 0.0
    >>> ude = DiscreteUDE(FirstOrderFilter(time_constant_s=0.05), sample_time_s)
    >>> ude.reset(velocity_mps)
    >>> for _ in range(2000):                          # 2 s
    ...     force_n = -mass_kg * ude.estimate[0]          # cancel the estimate
    ...     model_acceleration = force_n / mass_kg        # f(x) + b u, known part
    ...     ude.hold(model_acceleration)                  # held over the sample
    ...     velocity_mps += sample_time_s * (model_acceleration + 0.6 / mass_kg)
    ...     dhat = ude.update(velocity_mps)               # measured velocity
    >>> round(float(dhat[0]) * mass_kg, 6)                # estimated force in [N]
    0.6
"""

from ude.estimator import ContinuousUDE, DiscreteUDE
from ude.exceptions import (
    EstimatorUsageError,
    InvalidParameterError,
    NonFiniteInputError,
    UDEError,
)
from ude.filters import (
    FILTERS,
    DoubleZeroErrorFilter,
    Filter,
    FirstOrderFilter,
    SecondOrderFilter,
    make_filter,
)

__all__ = [
    "ContinuousUDE",
    "DiscreteUDE",
    "Filter",
    "FirstOrderFilter",
    "SecondOrderFilter",
    "DoubleZeroErrorFilter",
    "FILTERS",
    "make_filter",
    "UDEError",
    "InvalidParameterError",
    "NonFiniteInputError",
    "EstimatorUsageError",
]
