"""LMI certificates, solved with Clarabel and verified independently.

What it offers:

- :func:`common_lyapunov`, :func:`max_common_decay_rate`: a common quadratic Lyapunov
  function of a set of matrices, and the largest common decay rate (bisection with certified
  jumps, optionally started from a neighbouring point's rate);
- :func:`verify_certificate`, :class:`LyapunovCertificate`: the independent check
  (``eigvalsh`` in the original coordinates, relative margin) that alone makes a certificate
  ``verified``;
- :mod:`.conic`: small LMI programs (symmetric, general and scalar unknowns, LMIs, a linear
  objective) handed to Clarabel without a modelling layer — the fast path of re-solves. The
  same problems can be stated in cvxpy (``backend="cvxpy"``), the reference path.

- :func:`average_dwell_time`, :func:`minimum_dwell_time` (:mod:`.dwell`): dwell-time bounds
  of switched linear systems from multiple Lyapunov functions.
- :func:`invariant_set`, :func:`default_box` (:mod:`.invariance`): an ellipsoid of velocities
  the robot's velocity dynamics provably never leave under bounded voltages and any switching
  or sliding, and the box around it that the certificates use.

Conventions are those of docs/model.md §10.
"""

from .certificate import VERIFY_TOL, LyapunovCertificate, verify_certificate
from .common import BACKENDS, SOLVERS, DecayRateResult, common_lyapunov, max_common_decay_rate
from .dwell import DwellTimeResult, average_dwell_time, minimum_dwell_time
from .invariance import (
    MAX_INVARIANT_WHEELS,
    InvariantSet,
    box_for_certificates,
    default_box,
    invariant_set,
    valid_from,
)

__all__ = [
    "BACKENDS",
    "MAX_INVARIANT_WHEELS",
    "SOLVERS",
    "VERIFY_TOL",
    "DecayRateResult",
    "DwellTimeResult",
    "InvariantSet",
    "LyapunovCertificate",
    "average_dwell_time",
    "box_for_certificates",
    "common_lyapunov",
    "default_box",
    "invariant_set",
    "max_common_decay_rate",
    "minimum_dwell_time",
    "valid_from",
    "verify_certificate",
]
