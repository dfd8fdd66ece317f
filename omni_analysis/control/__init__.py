"""What we do to the robot: tracking laws and the LMI synthesis of their feedback.

:mod:`.tracking` holds the computed-torque laws (average-model or switching-aware,
continuous or sampled) and the cascade law (pose error to a velocity command, LMI velocity
feedback); :mod:`.synthesis` designs that feedback (largest certified decay rate under an
input bound, smallest certified L2 gain) and certifies the cascade's error dynamics.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

_EXPORTS = {
    "CascadeCertificate": ".synthesis",
    "VelocityFeedback": ".synthesis",
    "cascade_certificate": ".synthesis",
    "hinf_velocity_feedback": ".synthesis",
    "synthesize_velocity_feedback": ".synthesis",
    "TrackingGains": ".tracking",
    "cascade_tracking": ".tracking",
    "computed_torque": ".tracking",
    "tracking_gains": ".tracking",
}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = attach(__name__, _EXPORTS)

if TYPE_CHECKING:
    from .synthesis import CascadeCertificate as CascadeCertificate
    from .synthesis import VelocityFeedback as VelocityFeedback
    from .synthesis import cascade_certificate as cascade_certificate
    from .synthesis import hinf_velocity_feedback as hinf_velocity_feedback
    from .synthesis import synthesize_velocity_feedback as synthesize_velocity_feedback
    from .tracking import TrackingGains as TrackingGains
    from .tracking import cascade_tracking as cascade_tracking
    from .tracking import computed_torque as computed_torque
    from .tracking import tracking_gains as tracking_gains
