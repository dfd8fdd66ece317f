"""Compiled closed loop: the tracking laws and the applied input.

Mirrors ``tracking._Law`` (without encoder quantisation, which stays interpreted),
``tracking._CascadeLaw`` and ``FeedbackLaw.applied``: ``u = sat(u_ff + law)``, the law
evaluated at every stage (continuous) or held between sample instants (sampled). The
controller is one tuple, ``ctl = (ci, cf, limits, held, La)``:

- ``ci`` (int64): kind (``OPEN``, ``CONTINUOUS``, ``SAMPLED``), switching model (1) or
  average (0), saturation on (1), reference kind (``CIRCLE`` or ``LINE``), law
  (``COMPUTED_TORQUE`` or ``CASCADE``);
- ``cf``: ``kp`` (3), ``kd`` (3), then the reference: a circle's ``cx, cy, r, alpha, beta,
  phase, theta0`` or a line's ``start`` (3) and ``rate`` (3); for the cascade law ``kp`` is
  ``cf[0]`` and its velocity feedback ``K`` (N x 3, by rows) starts at ``cf[13]``;
- ``limits`` the saturation [V], ``held`` the sampled law's output, ``La`` the average radii.
"""

from __future__ import annotations

import math

import numpy as np

from .discrete import radii_at
from .kernels import IV, P0, P1, P2, M, inline_kernel, kernel, solve3

OPEN, CONTINUOUS, SAMPLED = range(3)
CIRCLE, LINE = range(2)
COMPUTED_TORQUE, CASCADE = range(2)
K_START = 13
TWO_PI = 2.0 * math.pi


@kernel
def reference_motion(ci, cf, t, q, qd, qdd):  # type: ignore[no-untyped-def]
    """``(q, q_dot, q_ddot)`` of the reference at ``t`` (``pose_derivatives``)."""
    if ci[3] == CIRCLE:
        cx, cy, r, al, beta, phase, th0 = cf[6], cf[7], cf[8], cf[9], cf[10], cf[11], cf[12]
        a = al * t + phase
        c, s = math.cos(a), math.sin(a)
        q[0], q[1], q[2] = cx + r * c, cy + r * s, th0 + beta * t
        qd[0], qd[1], qd[2] = -r * al * s, r * al * c, beta
        qdd[0], qdd[1], qdd[2] = -r * al * al * c, -r * al * al * s, 0.0
    else:
        for k in range(3):
            q[k] = cf[6 + k] + cf[9 + k] * t
            qd[k] = cf[9 + k]
            qdd[k] = 0.0


@kernel
def computed_torque(prm, dirs, ci, cf, La, t, y, radii, out):  # type: ignore[no-untyped-def]
    """The computed-torque voltages at ``(t, y)`` into ``out`` (N,) (docs/model.md §2)."""
    th, vx, vy, w = y[2], y[3], y[4], y[5]
    c, s = math.cos(th), math.sin(th)
    q = np.empty(3)
    qd = np.empty(3)
    qdd = np.empty(3)
    reference_motion(ci, cf, t, q, qd, qdd)
    e = np.empty(3)
    for k in range(3):
        e[k] = q[k] - y[k]
    e[2] = e[2] - TWO_PI * round(e[2] / TWO_PI)
    de0 = qd[0] - (c * vx - s * vy)
    de1 = qd[1] - (s * vx + c * vy)
    de2 = qd[2] - w
    a0 = qdd[0] + cf[3] * de0 + cf[0] * e[0]
    a1 = qdd[1] + cf[4] * de1 + cf[1] * e[1]
    a2 = qdd[2] + cf[5] * de2 + cf[2] * e[2]
    ax = a0 + w * (s * vx + c * vy)
    ay = a1 - w * (c * vx - s * vy)
    vd = np.empty(3)
    vd[0], vd[1], vd[2] = c * ax + s * ay, -s * ax + c * ay, a2
    L = radii if ci[1] == 1 else La
    inverse_dynamics(prm, dirs, L, vd, y[3:6], out)


@kernel
def inverse_dynamics(prm, dirs, L, vd, V, out):  # type: ignore[no-untyped-def]
    """Voltages with ``M2(L) vd + C2(L, V[2]) V = B2(L) out`` (least norm for N > 3)."""
    N = dirs.shape[0]
    w, vx, vy = V[2], V[0], V[1]
    JtJ = np.zeros((3, 3))
    for i in range(N):
        for a in range(3):
            ja = dirs[i, a] if a < 2 else L[i]
            for b in range(3):
                jb = dirs[i, b] if b < 2 else L[i]
                JtJ[a, b] += ja * jb
    wrench = np.empty(3)
    m1 = (prm[M], prm[M], prm[IV])
    for a in range(3):
        acc = 0.0
        for b in range(3):
            acc += JtJ[a, b] * (prm[P0] * vd[b] + prm[P1] * V[b])
        wrench[a] = m1[a] * vd[a] + acc
    wrench[0] -= prm[M] * w * vy
    wrench[1] += prm[M] * w * vx
    if N == 3:  # B2 u = p2 J^T u = wrench
        Jt = np.empty((3, 3))
        for a in range(3):
            for i in range(3):
                Jt[a, i] = dirs[i, a] if a < 2 else L[i]
        solve3(Jt, wrench, out)
        for i in range(3):
            out[i] /= prm[P2]
    else:  # least-norm voltages: u = J (J^T J)^-1 wrench / p2
        lam = np.empty(3)
        solve3(JtJ, wrench, lam)
        for i in range(N):
            out[i] = (dirs[i, 0] * lam[0] + dirs[i, 1] * lam[1] + L[i] * lam[2]) / prm[P2]


@kernel
def cascade(prm, dirs, ci, cf, La, t, y, radii, out):  # type: ignore[no-untyped-def]
    """The cascade law's voltages at ``(t, y)`` into ``out`` (``tracking._CascadeLaw``)."""
    N = dirs.shape[0]
    th, w = y[2], y[5]
    c, s = math.cos(th), math.sin(th)
    q = np.empty(3)
    qd = np.empty(3)
    qdd = np.empty(3)
    reference_motion(ci, cf, t, q, qd, qdd)
    kp = cf[0]
    e = np.empty(3)
    for k in range(3):
        e[k] = q[k] - y[k]
    e[2] = e[2] - TWO_PI * round(e[2] / TWO_PI)
    world = np.empty(3)
    rate = np.empty(3)
    qdot0 = c * y[3] - s * y[4]
    qdot1 = s * y[3] + c * y[4]
    rate[0] = qdd[0] + kp * (qd[0] - qdot0)
    rate[1] = qdd[1] + kp * (qd[1] - qdot1)
    rate[2] = qdd[2] + kp * (qd[2] - w)
    for k in range(3):
        world[k] = qd[k] + kp * e[k]
    Vc = np.empty(3)
    Vc[0], Vc[1], Vc[2] = c * world[0] + s * world[1], -s * world[0] + c * world[1], world[2]
    vd = np.empty(3)
    vd[0] = c * rate[0] + s * rate[1] + w * Vc[1]
    vd[1] = -s * rate[0] + c * rate[1] - w * Vc[0]
    vd[2] = rate[2]
    L = radii if ci[1] == 1 else La
    inverse_dynamics(prm, dirs, L, vd, Vc, out)
    for i in range(N):
        acc = 0.0
        for k in range(3):
            acc += cf[K_START + 3 * i + k] * (Vc[k] - y[3 + k])
        out[i] += acc


@kernel
def law(prm, dirs, ci, cf, La, t, y, radii, out):  # type: ignore[no-untyped-def]
    """The controller's law at ``(t, y)``: computed torque or the cascade."""
    if ci[4] == CASCADE:
        cascade(prm, dirs, ci, cf, La, t, y, radii, out)
    else:
        computed_torque(prm, dirs, ci, cf, La, t, y, radii, out)


@inline_kernel
def is_closed(ctl):  # type: ignore[no-untyped-def]
    """A controller or a saturation acts on the input."""
    ci = ctl[0]
    return ci[0] != OPEN or ci[2] == 1


@kernel
def applied_input(prm, dirs, disc, ctl, t, y, U, s, Ua):  # type: ignore[no-untyped-def]
    """``Ua[0] = sat(U[s] + law(t, y))``: the voltage the motors get."""
    ci, cf, limits, held, La = ctl
    N = dirs.shape[0]
    if ci[0] == OPEN:
        for i in range(N):
            Ua[0, i] = U[s, i]
    elif ci[0] == CONTINUOUS:
        radii = np.empty(N)
        radii_at(dirs, disc, y, radii)
        fb = np.empty(N)
        law(prm, dirs, ci, cf, La, t, y, radii, fb)
        for i in range(N):
            Ua[0, i] = U[s, i] + fb[i]
    else:
        for i in range(N):
            Ua[0, i] = U[s, i] + held[i]
    if ci[2] == 1:
        for i in range(N):
            Ua[0, i] = min(max(Ua[0, i], -limits[i]), limits[i])


@kernel
def sample_law(prm, dirs, disc, ctl, t, y):  # type: ignore[no-untyped-def]
    """A sampled law's update at its instant ``t``: ``held = law(t, y)``."""
    ci, cf, _limits, held, La = ctl
    radii = np.empty(dirs.shape[0])
    radii_at(dirs, disc, y, radii)
    law(prm, dirs, ci, cf, La, t, y, radii, held)
