"""Compiled right-hand sides of the simulator: model matrices, the three vector fields, inputs.

Every function mirrors one of the interpreted core (``_plant.py``, ``inputs.py``,
``references.py``) operation for operation, so the two cores agree to round-off. Data is
passed as flat arrays and tuples of arrays (numba's nopython mode has no classes here):

- ``prm`` = ``(m, Iv, p0, p1, p2, R, D_in, D_out, sector_width)``, ``dirs`` (N, 2);
- the discrete state ``disc`` (see :func:`new_discrete_state`);
- the input ``inp`` (see :func:`input_at`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Compiled once per machine (cached on disk), IEEE arithmetic without Python's division
#: checks (a zero division gives inf/nan as in numpy, which the step control rejects).
kernel = njit(cache=True, error_model="numpy", nogil=True)
#: The same, inlined into the caller (small hot helpers).
inline_kernel = njit(cache=True, error_model="numpy", nogil=True, inline="always")

M, IV, P0, P1, P2, RW, D_IN, D_OUT, SECTOR = range(9)
# ist (int64 array of the discrete state): mode, any sliding, fixed model, filippov, rows
I_MODE, I_ANY, I_FIXED, I_FILIPPOV, I_ROWS = range(5)
# input kinds
HARMONIC, LINE, CONSTANT, SAMPLED, HELD = range(5)
# event-row kinds (as in _hybrid.py)
UP, LO, EXIT_LO, EXIT_UP = range(4)


@inline_kernel
def copy_into(dst, src):  # type: ignore[no-untyped-def]
    """``dst[:] = src`` for 1-D arrays, as a loop (no broadcasting checks to compile)."""
    for j in range(src.size):
        dst[j] = src[j]


@kernel
def radius_of_sector(prm: np.ndarray, s: int) -> float:
    """Even sectors touch on ``D_out``, odd ones on ``D_in``."""
    return prm[D_OUT] if (s & 1) == 0 else prm[D_IN]


@kernel
def frame_matrices(prm, dirs, radii, omega, M2, C2):  # type: ignore[no-untyped-def]
    """Eq. (9): fill ``M2`` and ``C2`` (3, 3) for contact radii ``radii``; ``B2 = p2 J^T``."""
    N = dirs.shape[0]
    for a in range(3):
        for b in range(3):
            acc = 0.0
            for i in range(N):
                ja = dirs[i, a] if a < 2 else radii[i]
                jb = dirs[i, b] if b < 2 else radii[i]
                acc += ja * jb
            M2[a, b] = prm[P0] * acc
            C2[a, b] = prm[P1] * acc
    M2[0, 0] += prm[M]
    M2[1, 1] += prm[M]
    M2[2, 2] += prm[IV]
    C2[0, 1] -= prm[M] * omega
    C2[1, 0] += prm[M] * omega


@inline_kernel
def solve3(A, b, x):  # type: ignore[no-untyped-def]
    """``x = A^-1 b`` for a 3x3 ``A``: :func:`solve3_values` on arrays."""
    x[0], x[1], x[2] = solve3_values(
        A[0, 0], A[0, 1], A[0, 2], A[1, 0], A[1, 1], A[1, 2], A[2, 0], A[2, 1], A[2, 2],
        b[0], b[1], b[2],
    )  # fmt: skip


@inline_kernel
def solve3_values(a00, a01, a02, a10, a11, a12, a20, a21, a22, r0, r1, r2):  # type: ignore[no-untyped-def]
    """``A^-1 b`` for a 3x3 ``A`` given by rows: LU with partial pivoting (LAPACK's gesv order).

    In scalars (no temporary arrays: this runs at every stage while a wheel slides, and in
    the tracking laws at every stage of a closed loop).
    """
    # column 0: the first row of largest magnitude is the pivot
    if abs(a10) > abs(a00) and abs(a10) >= abs(a20):
        a00, a01, a02, a10, a11, a12 = a10, a11, a12, a00, a01, a02
        r0, r1 = r1, r0
    elif abs(a20) > abs(a00) and abs(a20) > abs(a10):
        a00, a01, a02, a20, a21, a22 = a20, a21, a22, a00, a01, a02
        r0, r2 = r2, r0
    f = a10 / a00
    a11 -= f * a01
    a12 -= f * a02
    r1 -= f * r0
    f = a20 / a00
    a21 -= f * a01
    a22 -= f * a02
    r2 -= f * r0
    if abs(a21) > abs(a11):
        a11, a12, a21, a22 = a21, a22, a11, a12
        r1, r2 = r2, r1
    f = a21 / a11
    a22 -= f * a12
    r2 -= f * r1
    x2 = r2 / a22
    x1 = (r1 - a12 * x2) / a11
    x0 = (r0 - a01 * x1 - a02 * x2) / a00
    return x0, x1, x2


@kernel
def mode_matrix(prm, dirs, radii, P):  # type: ignore[no-untyped-def]
    """``P`` with ``d/dt (V, phi) = P @ [V, omega*V, u]`` for fixed radii (eqs. 7, 9)."""
    N = dirs.shape[0]
    M2 = np.empty((3, 3))
    C2 = np.empty((3, 3))
    frame_matrices(prm, dirs, radii, 0.0, M2, C2)
    Minv = np.empty((3, 3))
    e = np.zeros(3)
    col = np.empty(3)
    for k in range(3):
        for i in range(3):
            e[i] = 1.0 if i == k else 0.0
        solve3(M2, e, col)
        for i in range(3):
            Minv[i, k] = col[i]
    m = prm[M]
    P.fill(0.0)
    for a in range(3):
        for b in range(3):
            acc = 0.0
            for k in range(3):
                acc += Minv[a, k] * C2[k, b]
            P[a, b] = -acc
        # -Minv @ (m S), S = [[0, -1, 0], [1, 0, 0], [0, 0, 0]]
        P[a, 3] = -(Minv[a, 1] * m)
        P[a, 4] = -(Minv[a, 0] * -m)
        P[a, 5] = 0.0
        for i in range(N):
            acc = 0.0
            for k in range(3):
                jk = dirs[i, k] if k < 2 else radii[i]
                acc += Minv[a, k] * (prm[P2] * jk)
            P[a, 6 + i] = acc
    for i in range(N):
        P[3 + i, 0] = dirs[i, 0] / prm[RW]
        P[3 + i, 1] = dirs[i, 1] / prm[RW]
        P[3 + i, 2] = radii[i] / prm[RW]


@inline_kernel
def pose_rates(y, OUT, r):  # type: ignore[no-untyped-def]
    """Eq. (2): world-frame pose rates from the body velocity, into ``OUT[r, :3]``."""
    c, s = math.cos(y[2]), math.sin(y[2])
    OUT[r, 0] = c * y[3] - s * y[4]
    OUT[r, 1] = s * y[3] + c * y[4]
    OUT[r, 2] = y[5]


@inline_kernel
def load_z(y, U, s, z):  # type: ignore[no-untyped-def]
    """``z = [V, omega V, u]`` with ``u = U[s]``."""
    vx, vy, w = y[3], y[4], y[5]
    z[0], z[1], z[2] = vx, vy, w
    z[3], z[4], z[5] = w * vx, w * vy, w * w
    for i in range(U.shape[1]):
        z[6 + i] = U[s, i]


@inline_kernel
def fixed_rhs(P, y, U, s, OUT, r, z):  # type: ignore[no-untyped-def]
    """One mode's vector field into ``OUT[r]``: ``P @ [V, omega V, u]`` with ``u = U[s]``.

    The shaft rows of ``P`` vanish beyond the velocity columns (eq. 7), so only those are
    summed (adding exact zeros would not change a bit).
    """
    load_z(y, U, s, z)
    rows, cols = P.shape
    for a in range(3):
        acc = 0.0
        for b in range(cols):
            acc += P[a, b] * z[b]
        OUT[r, 3 + a] = acc
    for a in range(3, rows):
        acc = 0.0
        for b in range(3):
            acc += P[a, b] * z[b]
        OUT[r, 3 + a] = acc
    pose_rates(y, OUT, r)


@kernel
def equivalent_radii(dirs, y, base, sliding, radii):  # type: ignore[no-untyped-def]
    """Contact radii with ``L* = -(d.v)/omega`` for the sliding wheels."""
    for i in range(base.size):
        if sliding[i]:
            radii[i] = -(dirs[i, 0] * y[3] + dirs[i, 1] * y[4]) / y[5]
        else:
            radii[i] = base[i]


@kernel
def shaft_rates(prm, dirs, y, radii, sliding, OUT, r):  # type: ignore[no-untyped-def]
    """Eq. (7)'s shaft rates into ``OUT[r, 6:]``, zero for sliding wheels."""
    for i in range(radii.size):
        if sliding[i]:
            OUT[r, 6 + i] = 0.0
        else:
            OUT[r, 6 + i] = (dirs[i, 0] * y[3] + dirs[i, 1] * y[4] + radii[i] * y[5]) / prm[RW]


@inline_kernel
def scratch_size(n_wheels):  # type: ignore[no-untyped-def]
    """Length of the scratch vector ``z`` the vector fields use (see :func:`sliding_rhs`)."""
    return 30 + 2 * n_wheels


@kernel
def sliding_rhs(prm, dirs, base, sliding, y, U, s, OUT, r, z):  # type: ignore[no-untyped-def]
    """Eq. (9) with the equivalent radius of each sliding wheel (NaN where it is not finite).

    ``z`` (:func:`scratch_size`) holds, after the ``6 + N`` entries of ``[V, omega V, u]``,
    the radii, ``M2``, ``C2``, the right-hand side and the solution: no temporary arrays.
    """
    N = base.size
    o = 6 + N
    radii = z[o : o + N]
    equivalent_radii(dirs, y, base, sliding, radii)
    for i in range(N):
        if not math.isfinite(radii[i]):
            for j in range(OUT.shape[1]):
                OUT[r, j] = np.nan
            return
    M2 = z[o + N : o + N + 9].reshape((3, 3))
    C2 = z[o + N + 9 : o + N + 18].reshape((3, 3))
    frame_matrices(prm, dirs, radii, y[5], M2, C2)
    rhs3 = z[o + N + 18 : o + N + 21]
    for a in range(3):
        acc = 0.0
        for i in range(N):
            ja = dirs[i, a] if a < 2 else radii[i]
            acc += prm[P2] * ja * U[s, i]
        rhs3[a] = acc - (C2[a, 0] * y[3] + C2[a, 1] * y[4] + C2[a, 2] * y[5])
    vdot = z[o + N + 21 : o + N + 24]
    solve3(M2, rhs3, vdot)
    OUT[r, 3], OUT[r, 4], OUT[r, 5] = vdot[0], vdot[1], vdot[2]
    shaft_rates(prm, dirs, y, radii, sliding, OUT, r)
    pose_rates(y, OUT, r)


@kernel
def filippov_rhs(prm, dirs, base, sliding, Pst, idx, L_lo, L_up, k, y, U, s, OUT, r, z):  # type: ignore[no-untyped-def]
    """Filippov's convex combination of the corner modes whose shaft rates cancel."""
    N = base.size
    radii = z[6 + N : 6 + 2 * N]  # scratch (see sliding_rhs)
    equivalent_radii(dirs, y, base, sliding, radii)
    load_z(y, U, s, z)
    acc0 = acc1 = acc2 = 0.0
    cols = Pst.shape[2]
    for c in range(1 << k):
        weight = 1.0
        for j in range(k):
            lam = (L_up[j] - radii[idx[j]]) / (L_up[j] - L_lo[j])
            weight *= (1.0 - lam) if (c >> (k - 1 - j)) & 1 else lam
        v0 = v1 = v2 = 0.0
        for b in range(cols):
            v0 += Pst[c, 0, b] * z[b]
            v1 += Pst[c, 1, b] * z[b]
            v2 += Pst[c, 2, b] * z[b]
        acc0 += weight * v0
        acc1 += weight * v1
        acc2 += weight * v2
    OUT[r, 3], OUT[r, 4], OUT[r, 5] = acc0, acc1, acc2
    shaft_rates(prm, dirs, y, radii, sliding, OUT, r)
    pose_rates(y, OUT, r)


@kernel
def hold(T, Us, t, U, j):  # type: ignore[no-untyped-def]
    """``U[j] = `` the sample ``Us[:, k]`` of the last ``T[k] <= t`` (zero-order hold).

    Before ``T[0]`` the first sample; the loop steps onto every ``T[k]`` and evaluates the
    last stages before it just below ``T[k]``, so a step never mixes two samples.
    """
    lo, hi = 0, T.size
    while hi - lo > 1:  # T[lo] <= t < T[hi] (T[T.size] read as +inf)
        mid = (lo + hi) // 2
        if T[mid] <= t:
            lo = mid
        else:
            hi = mid
    for i in range(Us.shape[0]):
        U[j, i] = Us[i, lo]


@kernel
def interpolate(T, Us, t, U, j):  # type: ignore[no-untyped-def]
    """``U[j] = `` the samples ``Us`` (N, K) at ``T`` interpolated linearly at ``t``."""
    K = T.size
    if t <= T[0] or t >= T[K - 1]:
        edge = 0 if t <= T[0] else K - 1
        for i in range(Us.shape[0]):
            U[j, i] = Us[i, edge]
        return
    lo, hi = 0, K - 1
    while hi - lo > 1:  # T[lo] <= t < T[hi]
        mid = (lo + hi) // 2
        if T[mid] <= t:
            lo = mid
        else:
            hi = mid
    for i in range(Us.shape[0]):
        slope = (Us[i, hi] - Us[i, lo]) / (T[hi] - T[lo])
        U[j, i] = slope * (t - T[lo]) + Us[i, lo]


@kernel
def input_at(inp, times, U):  # type: ignore[no-untyped-def]
    """Fill ``U`` (len(times), N) with the built-in input at ``times``.

    ``inp = (kind, fpar, coef, K_acc, K_damp, K_cor, T, Us)``: a circle's inverse dynamics
    (``coef @ [1, cos chi, sin chi]``, ``chi = fpar[0] t + fpar[1]``), a line's
    (``fpar = start, rate``; ``K_acc Vdot + K_damp V + omega K_cor V``), constant voltages
    (``Us[:, 0]``), or samples ``Us`` at ``T`` interpolated linearly or held.
    """
    kind, fpar, coef, K_acc, K_damp, K_cor, T, Us = inp
    N = U.shape[1]
    for j in range(times.size):
        t = times[j]
        if kind[0] == HARMONIC:
            chi = fpar[0] * t + fpar[1]
            cc, ss = math.cos(chi), math.sin(chi)
            for i in range(N):
                U[j, i] = coef[i, 0] * 1.0 + coef[i, 1] * cc + coef[i, 2] * ss
        elif kind[0] == LINE:
            th = fpar[2] + fpar[5] * t
            c, s = math.cos(th), math.sin(th)
            qd0, qd1, qd2 = fpar[3], fpar[4], fpar[5]
            V0 = c * qd0 + s * qd1
            V1 = -s * qd0 + c * qd1
            V2 = qd2
            D0 = c * 0.0 + s * 0.0 + qd2 * V1
            D1 = -s * 0.0 + c * 0.0 - qd2 * V0
            D2 = 0.0
            for i in range(N):
                acc = K_acc[i, 0] * D0 + K_acc[i, 1] * D1 + K_acc[i, 2] * D2
                damp = K_damp[i, 0] * V0 + K_damp[i, 1] * V1 + K_damp[i, 2] * V2
                cor = K_cor[i, 0] * V0 + K_cor[i, 1] * V1 + K_cor[i, 2] * V2
                U[j, i] = acc + damp + V2 * cor
        elif kind[0] == CONSTANT:
            for i in range(N):
                U[j, i] = Us[i, 0]
        elif kind[0] == HELD:
            hold(T, Us, t, U, j)
        else:
            interpolate(T, Us, t, U, j)
