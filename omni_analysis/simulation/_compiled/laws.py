"""Compiled closed loop: the tracking laws and the applied input.

Mirrors ``tracking._Law`` (without encoder quantisation, which stays interpreted),
``tracking.CascadeLaw`` and ``FeedbackLaw.applied``: ``u = sat(u_ff + law)``, the law
evaluated at every stage (continuous) or held between sample instants (sampled). The
controller is one tuple, ``ctl = (ci, cf, limits, held, La, ws, when, aux, fns)``:

- ``ci`` (int64, ``N_CI``): kind (``OPEN``, ``CONTINUOUS``, ``SAMPLED``, or ``EXTERNAL``: a
  sampled controller whose output the caller sets at each sample instant, the loop pausing
  there), switching model (1) or average (0), saturation on (1), reference kind (``CIRCLE``
  or ``LINE``), law (``COMPUTED_TORQUE``, ``CASCADE``, ``LTI`` or ``USER``: the user's
  compiled functions ``fns``), an LTI or user law's number of states ``nc`` and of inputs
  ``m``, and a flag (with the output's index) set when a user function returned a
  non-finite value;
- ``cf``: ``kp`` (3), ``kd`` (3), then the reference: a circle's ``cx, cy, r, alpha, beta,
  phase, theta0`` or a line's ``start`` (3) and ``rate`` (3); for the cascade law ``kp`` is
  ``cf[0]`` and its velocity feedback ``K`` (N x 3, by rows) starts at ``cf[13]``; for a
  LTI law ``A`` (nc x nc), ``B`` (nc x m), ``C`` (N x nc), ``D`` (N x m) by rows, the plant
  outputs it reads (``m`` indices into ``x .. phiN, L1..LN``) and a discrete law's state
  ``xd`` (nc), updated in place (:func:`lti_update`); a continuous LTI law's state is the
  tail of the integrated state ``y[6 + N:]``; a discrete user law keeps only the indices
  and ``xd``;
- ``limits`` the saturation [V], ``held`` the sampled law's output, ``La`` the average radii,
  ``ws`` (4, N) scratch for the radii, the law's output, an input and an applied input,
  ``when`` (1) scratch for a time (no allocation at a stage or an output row), ``aux``: the
  time of a non-finite user output, then scratch for the controller's inputs (``6 + 2N``);
- ``fns``: two compiled functions ``f(t, a, b, out)`` (``FUNCTION_SIGNATURE``): a continuous
  user law's ``k(t, x)`` (``a = x``), or a discrete one's output and update
  (``a = xd``, ``b = uc``); placeholders that do nothing for every other law, so the core
  is compiled once for all of them.
"""

from __future__ import annotations

import math

import numpy as np

from .discrete import radii_at
from .kernels import IV, P0, P1, P2, M, inline_kernel, kernel, solve3_values

OPEN, CONTINUOUS, SAMPLED, EXTERNAL = range(4)
CIRCLE, LINE = range(2)
COMPUTED_TORQUE, CASCADE, LTI, USER = range(4)
N_CI = 9
I_NC, I_M, I_BAD, I_BAD_OUTPUT = 5, 6, 7, 8  # entries of ci
K_START = 13
TWO_PI = 2.0 * math.pi


@inline_kernel
def reference_motion(ci, cf, t):  # type: ignore[no-untyped-def]
    """``(q, q_dot, q_ddot)`` of the reference at ``t`` (``pose_derivatives``), 9 scalars."""
    if ci[3] == CIRCLE:
        cx, cy, r, al, beta, phase, th0 = cf[6], cf[7], cf[8], cf[9], cf[10], cf[11], cf[12]
        a = al * t + phase
        c, s = math.cos(a), math.sin(a)
        return (
            cx + r * c, cy + r * s, th0 + beta * t,
            -r * al * s, r * al * c, beta,
            -r * al * al * c, -r * al * al * s, 0.0,
        )  # fmt: skip
    return (
        cf[6] + cf[9] * t, cf[7] + cf[10] * t, cf[8] + cf[11] * t,
        cf[9], cf[10], cf[11],
        0.0, 0.0, 0.0,
    )  # fmt: skip


@inline_kernel
def wrapped(angle):  # type: ignore[no-untyped-def]
    """``angle`` reduced to ``[-pi, pi]`` (``math.remainder(angle, 2 pi)``)."""
    return angle - TWO_PI * round(angle / TWO_PI)


@inline_kernel
def computed_torque(prm, dirs, ci, cf, La, t, y, radii, out):  # type: ignore[no-untyped-def]
    """The computed-torque voltages at ``(t, y)`` into ``out`` (N,) (docs/model.md §2).

    In scalars, like every kernel here: no temporary arrays at a stage evaluation.
    """
    th, vx, vy, w = y[2], y[3], y[4], y[5]
    c, s = math.cos(th), math.sin(th)
    q0, q1, q2, qd0, qd1, qd2, qdd0, qdd1, qdd2 = reference_motion(ci, cf, t)
    e0, e1, e2 = q0 - y[0], q1 - y[1], wrapped(q2 - y[2])
    de0 = qd0 - (c * vx - s * vy)
    de1 = qd1 - (s * vx + c * vy)
    de2 = qd2 - w
    a0 = qdd0 + cf[3] * de0 + cf[0] * e0
    a1 = qdd1 + cf[4] * de1 + cf[1] * e1
    a2 = qdd2 + cf[5] * de2 + cf[2] * e2
    ax = a0 + w * (s * vx + c * vy)
    ay = a1 - w * (c * vx - s * vy)
    L = radii if ci[1] == 1 else La
    inverse_dynamics(prm, dirs, L, c * ax + s * ay, -s * ax + c * ay, a2, vx, vy, w, out)


@inline_kernel
def inverse_dynamics(prm, dirs, L, vd0, vd1, vd2, vx, vy, w, out):  # type: ignore[no-untyped-def]
    """Voltages with ``M2(L) vd + C2(L, w) V = B2(L) out`` (least norm for N > 3)."""
    N = dirs.shape[0]
    # J^T J by entries (rows of J: [d_i0, d_i1, L_i])
    s00 = s01 = s02 = s11 = s12 = s22 = 0.0
    for i in range(N):
        d0, d1, li = dirs[i, 0], dirs[i, 1], L[i]
        s00 += d0 * d0
        s01 += d0 * d1
        s02 += d0 * li
        s11 += d1 * d1
        s12 += d1 * li
        s22 += li * li
    p0, p1 = prm[P0], prm[P1]
    x0, x1, x2 = p0 * vd0 + p1 * vx, p0 * vd1 + p1 * vy, p0 * vd2 + p1 * w
    wr0 = prm[M] * vd0 + (0.0 + s00 * x0 + s01 * x1 + s02 * x2) - prm[M] * w * vy
    wr1 = prm[M] * vd1 + (0.0 + s01 * x0 + s11 * x1 + s12 * x2) + prm[M] * w * vx
    wr2 = prm[IV] * vd2 + (0.0 + s02 * x0 + s12 * x1 + s22 * x2)
    if N == 3:  # B2 u = p2 J^T u = wrench
        u0, u1, u2 = solve3_values(
            dirs[0, 0], dirs[1, 0], dirs[2, 0],
            dirs[0, 1], dirs[1, 1], dirs[2, 1],
            L[0], L[1], L[2],
            wr0, wr1, wr2,
        )  # fmt: skip
        out[0], out[1], out[2] = u0 / prm[P2], u1 / prm[P2], u2 / prm[P2]
    else:  # least-norm voltages: u = J (J^T J)^-1 wrench / p2
        l0, l1, l2 = solve3_values(s00, s01, s02, s01, s11, s12, s02, s12, s22, wr0, wr1, wr2)
        for i in range(N):
            out[i] = (dirs[i, 0] * l0 + dirs[i, 1] * l1 + L[i] * l2) / prm[P2]


@inline_kernel
def cascade(prm, dirs, ci, cf, La, t, y, radii, out):  # type: ignore[no-untyped-def]
    """The cascade law's voltages at ``(t, y)`` into ``out`` (``tracking.CascadeLaw``)."""
    N = dirs.shape[0]
    th, w = y[2], y[5]
    c, s = math.cos(th), math.sin(th)
    q0, q1, q2, qd0, qd1, qd2, qdd0, qdd1, qdd2 = reference_motion(ci, cf, t)
    kp = cf[0]
    qdot0 = c * y[3] - s * y[4]
    qdot1 = s * y[3] + c * y[4]
    rate0 = qdd0 + kp * (qd0 - qdot0)
    rate1 = qdd1 + kp * (qd1 - qdot1)
    rate2 = qdd2 + kp * (qd2 - w)
    world0 = qd0 + kp * (q0 - y[0])
    world1 = qd1 + kp * (q1 - y[1])
    world2 = qd2 + kp * wrapped(q2 - y[2])
    vc0, vc1, vc2 = c * world0 + s * world1, -s * world0 + c * world1, world2
    vd0 = c * rate0 + s * rate1 + w * vc1
    vd1 = -s * rate0 + c * rate1 - w * vc0
    L = radii if ci[1] == 1 else La
    inverse_dynamics(prm, dirs, L, vd0, vd1, rate2, vc0, vc1, vc2, out)
    for i in range(N):
        k = K_START + 3 * i
        out[i] += 0.0 + cf[k] * (vc0 - y[3]) + cf[k + 1] * (vc1 - y[4]) + cf[k + 2] * (vc2 - y[5])


@inline_kernel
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
    """``Ua[0] = sat(U[s] + law(t, y))``: the voltage the motors get.

    Reads the arrays of ``ctl`` one at a time, when needed. The stage loop of
    ``stepper.closed_loop_step`` does the open-loop and held-output cases itself
    (:func:`held_input`): a call that passes the state tuples costs more than they do.
    """
    ci = ctl[0]
    N = dirs.shape[0]
    if ci[0] == CONTINUOUS:
        ws = ctl[5]
        radii, fb = ws[0], ws[1]
        radii_at(dirs, disc, y, radii)
        if ci[4] == LTI:
            lti_output(ci, ctl[1], ctl[7], N, y, radii, fb)
        elif ci[4] == USER:
            ctl[8][0](t, y, ws[2], fb)
            check_finite(ci, ctl[7], t, fb)
        else:
            law(prm, dirs, ci, ctl[1], ctl[4], t, y, radii, fb)
        for i in range(N):
            Ua[0, i] = U[s, i] + fb[i]
        saturate(ci, ctl[2], Ua)
    else:
        held_input(ci, ctl[2], ctl[3], U, s, Ua)


@inline_kernel
def held_input(ci, limits, held, U, s, Ua):  # type: ignore[no-untyped-def]
    """:func:`applied_input` without a law at the stage: open loop or a sampled law's output."""
    for i in range(U.shape[1]):
        Ua[0, i] = U[s, i] if ci[0] == OPEN else U[s, i] + held[i]
    saturate(ci, limits, Ua)


@inline_kernel
def saturate(ci, limits, Ua):  # type: ignore[no-untyped-def]
    """Clip ``Ua[0]`` to ``[-limits, limits]`` when the loop saturates."""
    if ci[2] == 1:
        for i in range(Ua.shape[1]):
            Ua[0, i] = min(max(Ua[0, i], -limits[i]), limits[i])


@kernel
def sample_law(prm, dirs, disc, ctl, t, y):  # type: ignore[no-untyped-def]
    """A sampled law's update at its instant ``t``: ``held = law(t, y)`` (an LTI law's
    ``held = C xd + D uc``, then ``xd = A xd + B uc``)."""
    radii = ctl[5][0]
    radii_at(dirs, disc, y, radii)
    if ctl[0][4] == LTI:
        lti_update(ctl[0], ctl[1], dirs.shape[0], y, radii, ctl[3])
    elif ctl[0][4] == USER:
        user_update(ctl, dirs.shape[0], t, y, radii)
    else:
        law(prm, dirs, ctl[0], ctl[1], ctl[4], t, y, radii, ctl[3])


@inline_kernel
def lti_offsets(ci, N):  # type: ignore[no-untyped-def]
    """Where ``B, C, D``, the input indices and the state start in ``cf`` (``A`` at 0; a
    user law has only the indices, from 0, and the state)."""
    nc, m = ci[I_NC], ci[I_M]
    if ci[4] == USER:
        return 0, 0, 0, 0, m
    o_b = nc * nc
    o_c = o_b + nc * m
    o_d = o_c + N * nc
    o_i = o_d + N * m
    return o_b, o_c, o_d, o_i, o_i + m


@inline_kernel
def affine_row(cf, o_p, o_q, nc, m, i, x, o_x, u):  # type: ignore[no-untyped-def]
    """Row ``i`` of ``P x + Q u``: ``P`` (by rows, ``nc`` columns) from ``cf[o_p]``, ``Q``
    (``m`` columns) from ``cf[o_q]``, ``x`` read from ``x[o_x]`` on (an LTI law's ``C xd + D
    uc``, ``A xd + B uc``, with ``xd`` in ``cf`` or in the integrated state)."""
    acc = 0.0
    for j in range(nc):
        acc += cf[o_p + i * nc + j] * x[o_x + j]
    for j in range(m):
        acc += cf[o_q + i * m + j] * u[j]
    return acc


@kernel
def lti_update(ci, cf, N, y, radii, held):  # type: ignore[no-untyped-def]
    """A discrete-time LTI controller's sample: ``held = C xd + D uc``, ``xd = A xd + B uc``.

    ``uc`` are the plant outputs the controller reads: states ``y[k]`` for ``k < 6 + N``,
    contact radii after them (as ``io_controllers.IOController.plant_outputs``).
    """
    nc, m = ci[I_NC], ci[I_M]
    o_b, o_c, o_d, o_i, o_x = lti_offsets(ci, N)
    uc = np.empty(m)
    controller_inputs(cf, o_i, m, N, y, radii, uc)
    for i in range(N):
        held[i] = affine_row(cf, o_c, o_d, nc, m, i, cf, o_x, uc)
    x_next = np.empty(nc)
    for i in range(nc):
        x_next[i] = affine_row(cf, 0, o_b, nc, m, i, cf, o_x, uc)
    for i in range(nc):
        cf[o_x + i] = x_next[i]


@inline_kernel
def controller_inputs(cf, o_i, m, N, y, radii, uc):  # type: ignore[no-untyped-def]
    """``uc[j]``: the plant output the controller's input ``j`` reads (index ``cf[o_i + j]``
    into ``x .. phiN`` then ``L1..LN``)."""
    n_plant = 6 + N
    for j in range(m):
        k = int(cf[o_i + j])
        uc[j] = y[k] if k < n_plant else radii[k - n_plant]


@inline_kernel
def lti_output(ci, cf, aux, N, y, radii, out):  # type: ignore[no-untyped-def]
    """A continuous LTI law's output ``C xc + D uc`` (``xc = y[6 + N:]``); leaves ``uc`` in
    ``aux[1:]`` for :func:`controller_rates` at the same state."""
    nc, m = ci[I_NC], ci[I_M]
    _, o_c, o_d, o_i, _ = lti_offsets(ci, N)
    uc = aux[1 : 1 + m]
    controller_inputs(cf, o_i, m, N, y, radii, uc)
    for i in range(N):
        out[i] = affine_row(cf, o_c, o_d, nc, m, i, y, 6 + N, uc)


@inline_kernel
def controller_rates(ctl, N, y, OUT, r):  # type: ignore[no-untyped-def]
    """A continuous LTI law's ``A xc + B uc`` into ``OUT[r, 6 + N:]`` (after
    :func:`applied_input` at the same state left ``uc`` in ``aux``); nothing for other laws."""
    ci = ctl[0]
    if ci[0] != CONTINUOUS or ci[4] != LTI:
        return
    cf, nc, m = ctl[1], ci[I_NC], ci[I_M]
    uc = ctl[7][1 : 1 + m]
    n_plant = 6 + N
    for i in range(nc):
        OUT[r, n_plant + i] = affine_row(cf, 0, nc * nc, nc, m, i, y, n_plant, uc)


@inline_kernel
def check_finite(ci, aux, t, out):  # type: ignore[no-untyped-def]
    """Flag the first non-finite value a user function returned (time and output index)."""
    for i in range(out.size):
        if not math.isfinite(out[i]) and ci[I_BAD] == 0:
            ci[I_BAD], ci[I_BAD_OUTPUT] = 1, i
            aux[0] = t


@kernel
def user_update(ctl, N, t, y, radii):  # type: ignore[no-untyped-def]
    """A discrete user law's sample: ``held = output(t, xd, uc)``, ``xd = update(t, xd, uc)``."""
    ci, cf, held, fns = ctl[0], ctl[1], ctl[3], ctl[8]
    nc, m = ci[I_NC], ci[I_M]
    uc = np.empty(m)
    controller_inputs(cf, 0, m, N, y, radii, uc)
    xd = np.empty(nc)
    for i in range(nc):
        xd[i] = cf[m + i]
    fns[0](t, xd, uc, held)
    check_finite(ci, ctl[7], t, held)
    if nc > 0:
        x_next = np.empty(nc)
        fns[1](t, xd, uc, x_next)
        for i in range(nc):
            cf[m + i] = x_next[i]
