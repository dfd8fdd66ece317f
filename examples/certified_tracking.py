"""Certificates of the robot's velocity dynamics and an LMI-designed tracking controller.

1. An ellipsoid of velocities the robot never leaves under 24 V (docs/model.md §13), and one
   metric in which every contact mode's velocity dynamics contract on the box around it
   (LMIs at the 8 vertices; docs/model.md §12).
2. The certified bound of the detailed-vs-average velocity error on the paper's Case 2.
3. A velocity feedback synthesised by LMIs, in the cascade tracking law, sampled at 100 Hz,
   and the certificate's estimate along the run (its own mismatch at each integrator step)
   next to the measured errors.

Usage::

    python examples/certified_tracking.py
"""

from __future__ import annotations

import numpy as np

import omni_analysis as oa
from omni_analysis.certify.cascade import cascade_estimate
from omni_analysis.certify.contraction import contraction_certificate
from omni_analysis.control.synthesis import cascade_certificate, synthesize_velocity_feedback
from omni_analysis.control.tracking import cascade_tracking
from omni_analysis.lmi import default_box, invariant_set
from omni_analysis.model.references import paper_case
from omni_analysis.studies.error_bound import error_bound_study
from omni_analysis.studies.open_loop import open_loop_study


def main() -> None:
    p = oa.RobotParameters.paper()
    inv = invariant_set(p)
    print(
        f"invariant velocity ellipsoid under 24 V: verified {inv.verified}, |vx|, |vy|, |w| up "
        f"to {', '.join(f'{e:.2f}' for e in inv.extents)}"
    )
    box = default_box(p)
    cert = contraction_certificate(p, box, which="modes")
    print(
        f"contraction, every mode, |vx|,|vy| <= {box.v_bar:.2f} m/s, |w| <= {box.w_bar:.2f} "
        f"rad/s: rate {cert.decay_rate:.2f} 1/s, verified {cert.verified}"
    )

    study = open_loop_study(p, 2)
    chk = error_bound_study(p, study.detailed, study.average, steps=study.detailed_steps())
    speed = chk.bound.components["speed"]
    print(
        f"case 2, planar velocity error: certified {speed.bound:.3f} m/s on the box, "
        f"estimated {chk.run_estimate['speed']:.4f} from the run's g(t), measured "
        f"{chk.measured['speed']:.4f} (holds: {chk.holds})"
    )

    fb = synthesize_velocity_feedback(p, u_bar=6.0)
    whole = cascade_certificate(p, fb, kp=5.0)
    print(
        f"velocity feedback: rate {fb.decay_rate:.1f} 1/s, pose and velocity together "
        f"{whole.decay_rate:.1f} 1/s at any heading, verified {fb.verified and whole.verified}"
    )
    ref = paper_case(2)
    ctrl = cascade_tracking(p, ref, fb.K, kp=5.0, model="average", dt=0.01)
    res = oa.simulate(
        p,
        None,
        30.0,
        initial_state=ref.initial_state(np.zeros(3)),
        controller=ctrl,
        saturation=24.0,
    )
    est = cascade_estimate(p, res, ref, fb, kp=5.0, model="average")
    print(
        f"cascade, average feedforward, 100 Hz: position error "
        f"{1e3 * est.position_measured:.2f} mm, estimated {1e3 * est.position_estimate:.2f} mm "
        f"from the run (covers: {est.covers})"
    )


if __name__ == "__main__":
    main()
