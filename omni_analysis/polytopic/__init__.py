"""Certificates of the nonlinear velocity dynamics on a velocity box (LMIs at its vertices).

In every contact mode the velocity dynamics ``M2(L) V' = B2(L) u - C2(L, omega) V`` have a
Jacobian in ``V`` that is *affine* in ``V = (vx, vy, omega)`` and does not depend on ``u``,
so an LMI that holds at the eight vertices of a box holds on the whole box
(docs/model.md §12). What it offers:

- :class:`VelocityBox`, :func:`default_box`: ``|vx|, |vy| <= v_bar``, ``|omega| <= w_bar``
  and the input bound ``|u_i| <= u_max``;
- :func:`contraction_certificate`: one ``P`` and rate ``lambda`` with
  ``J_i(v)^T P + P J_i(v) <= -2 lambda P`` at every vertex ``v`` and every mode ``i`` (or for
  the average model alone), verified with ``eigvalsh`` at every vertex;
  :func:`largest_certified_box` and :func:`contraction_map` (the rate against
  ``v_bar, w_bar``);
- :func:`box_perturbation_bound`: a proven bound of ``||g||`` (detailed minus average velocity
  rate) over the box, the inputs and the radii, and :func:`error_bound`: the certified bound
  of the velocity error between the detailed and the average model that follows from the
  average model's contraction, with the pose-error bound it implies;
  :func:`check_error_bound`: that bound on a box fitted around two runs, next to the error
  they actually show; :func:`robot_certificates`: all of it for one robot, as reported;
- :func:`synthesize_velocity_feedback` (largest certified decay rate under an input bound)
  and :func:`hinf_velocity_feedback` (smallest certified L2 gain from the model mismatch to
  the velocity error): one ``P`` for every mode at every vertex, for the cascade tracking law
  :func:`omni_analysis.tracking.cascade_tracking`; :func:`cascade_certificate`: a Lyapunov
  function of the cascade's pose and velocity error at any heading; :func:`cascade_bound`: what that
  certificate says along one closed-loop run, next to the errors the run shows.
"""

from .bound import BoxPerturbationBound, ErrorBound, box_perturbation_bound, error_bound
from .box import VelocityBox, default_box, vertex_jacobians
from .closed_loop import CascadeBound, cascade_bound
from .compare import BoundCheck, check_error_bound
from .contraction import (
    ContractionCertificate,
    ContractionMap,
    contraction_certificate,
    contraction_map,
    largest_certified_box,
)
from .robot import RobotCertificates, robot_certificates
from .synthesis import (
    CascadeCertificate,
    VelocityFeedback,
    cascade_certificate,
    hinf_velocity_feedback,
    synthesize_velocity_feedback,
)

__all__ = [
    "BoundCheck",
    "BoxPerturbationBound",
    "CascadeBound",
    "CascadeCertificate",
    "ContractionCertificate",
    "ContractionMap",
    "ErrorBound",
    "RobotCertificates",
    "VelocityBox",
    "VelocityFeedback",
    "box_perturbation_bound",
    "cascade_bound",
    "cascade_certificate",
    "check_error_bound",
    "contraction_certificate",
    "contraction_map",
    "default_box",
    "error_bound",
    "hinf_velocity_feedback",
    "largest_certified_box",
    "robot_certificates",
    "synthesize_velocity_feedback",
    "vertex_jacobians",
]
