"""Compiled discrete state of the detailed model: sectors, sliding wheels, event rows, the RHS.

Mirrors ``_hybrid.py``. The discrete state is one tuple of arrays,
``disc = (ist, sectors, sliding, lower, base, P, G, g0, row_wheel, row_kind, Pst, idx, L_lo,
L_up)``; ``ist`` holds the scalars (mode, any sliding, fixed model, Filippov, number of event
rows). A fixed model (the average model or one mode) has no rows and a constant ``P``.
"""

from __future__ import annotations

import numpy as np

from .kernels import (
    EXIT_LO,
    EXIT_UP,
    I_ANY,
    I_FILIPPOV,
    I_FIXED,
    I_MODE,
    I_ROWS,
    LO,
    SECTOR,
    UP,
    copy_into,
    equivalent_radii,
    filippov_rhs,
    fixed_rhs,
    inline_kernel,
    kernel,
    mode_matrix,
    radius_of_sector,
    sliding_rhs,
)


def new_discrete_state(
    prm: np.ndarray,
    dirs: np.ndarray,
    sectors: np.ndarray,
    fixed_radii: np.ndarray | None,
    mode: int,
    filippov: bool,
    width: int,
) -> tuple[np.ndarray, ...]:
    """The discrete state at the start: a hybrid one from ``sectors``, or a fixed model.

    Parameters
    ----------
    prm, dirs : ndarray
        Robot data (see :mod:`.kernels`).
    sectors : ndarray of int64, shape (N,)
        Initial sector of each wheel (ignored for a fixed model).
    fixed_radii : ndarray or None
        Radii of a fixed model (the average model or one mode), else None.
    mode : int
        Mode index reported for a fixed model.
    filippov : bool
        Filippov sliding instead of the equivalent radius.
    width : int
        Columns of the event rows (the state size).

    Returns
    -------
    tuple of ndarray
        ``disc``, rebuilt (ready to integrate).
    """
    N = dirs.shape[0]
    ist = np.zeros(5, dtype=np.int64)
    ist[I_FIXED] = fixed_radii is not None
    ist[I_FILIPPOV] = bool(filippov)
    ist[I_MODE] = mode
    n_corners = (1 << N) if filippov and fixed_radii is None else 1
    disc = (
        ist,
        np.asarray(sectors, dtype=np.int64).copy(),
        np.zeros(N, dtype=np.bool_),
        np.zeros(N, dtype=np.int64),
        np.zeros(N) if fixed_radii is None else np.asarray(fixed_radii, dtype=float).copy(),
        np.zeros((3 + N, 6 + N)),
        np.zeros((2 * N, width)),
        np.zeros(2 * N),
        np.zeros(2 * N, dtype=np.int64),
        np.zeros(2 * N, dtype=np.int64),
        np.zeros((n_corners, 3, 6 + N)),
        np.zeros(N, dtype=np.int64),
        np.zeros(N),
        np.zeros(N),
    )
    if fixed_radii is not None:
        mode_matrix(prm, dirs, disc[4], disc[5])
    else:
        rebuild(prm, dirs, disc)
    return disc


@kernel
def rebuild(prm, dirs, disc):  # type: ignore[no-untyped-def]
    """Recompute the mode, the vector field's data and the event rows after an event."""
    ist, sectors, sliding, lower, base, P, G, g0, row_wheel, row_kind, Pst, idx, L_lo, L_up = disc
    N = sectors.size
    any_sliding = False
    mode = 1
    for i in range(N):
        base[i] = radius_of_sector(prm, sectors[i])
        if sliding[i]:
            any_sliding = True
        if (sectors[i] & 1) == 0:
            mode += 1 << (N - 1 - i)
    ist[I_ANY] = any_sliding
    ist[I_MODE] = 0 if any_sliding else mode
    if any_sliding and ist[I_FILIPPOV]:
        k = 0
        for i in range(N):
            if sliding[i]:
                idx[k] = i
                L_lo[k] = radius_of_sector(prm, lower[i])
                L_up[k] = radius_of_sector(prm, lower[i] + 1)
                k += 1
        radii = np.empty(N)
        Pc = np.empty(P.shape)
        for c in range(1 << k):
            copy_into(radii, base)
            for j in range(k):
                radii[idx[j]] = L_up[j] if (c >> (k - 1 - j)) & 1 else L_lo[j]
            mode_matrix(prm, dirs, radii, Pc)
            for a in range(3):
                for b in range(Pc.shape[1]):
                    Pst[c, a, b] = Pc[a, b]
    elif not any_sliding:
        mode_matrix(prm, dirs, base, P)
    w = prm[SECTOR]
    G.fill(0.0)
    for i in range(N):
        r = 2 * i
        row_wheel[r] = i
        row_wheel[r + 1] = i
        if not sliding[i]:
            s = sectors[i]
            G[r, 6 + i] = -1.0
            g0[r] = (s + 0.5) * w
            row_kind[r] = UP
            G[r + 1, 6 + i] = 1.0
            g0[r + 1] = -((s - 0.5) * w)
            row_kind[r + 1] = LO
        else:
            r_lo = radius_of_sector(prm, lower[i])
            r_up = radius_of_sector(prm, lower[i] + 1)
            G[r, 3], G[r, 4], G[r, 5] = dirs[i, 0], dirs[i, 1], r_lo
            g0[r] = 0.0
            row_kind[r] = EXIT_LO
            G[r + 1, 3], G[r + 1, 4], G[r + 1, 5] = -dirs[i, 0], -dirs[i, 1], -r_up
            g0[r + 1] = 0.0
            row_kind[r + 1] = EXIT_UP
    ist[I_ROWS] = 2 * N


@kernel
def n_rows(disc):  # type: ignore[no-untyped-def]
    """Number of event rows (0 for a fixed model)."""
    ist = disc[0]
    return 0 if ist[I_FIXED] else ist[I_ROWS]


@kernel
def radii_at(dirs, disc, y, out):  # type: ignore[no-untyped-def]
    """Contact radii at state ``y`` (``L*`` for the sliding wheels)."""
    ist, base, sliding = disc[0], disc[4], disc[2]
    if ist[I_ANY] and not ist[I_FIXED]:
        equivalent_radii(dirs, y, base, sliding, out)
    else:
        copy_into(out, base)


@inline_kernel
def is_fixed(disc):  # type: ignore[no-untyped-def]
    """Whether the vector field is one mode's (no wheel slides, or a fixed model)."""
    ist = disc[0]
    return ist[I_FIXED] or not ist[I_ANY]


@kernel
def rhs(prm, dirs, disc, y, U, s, OUT, r, z):  # type: ignore[no-untyped-def]
    """The vector field of the current discrete state at ``(y, U[s])``, into ``OUT[r]``."""
    ist, sliding, base, P, Pst, idx, L_lo, L_up = (
        disc[0],
        disc[2],
        disc[4],
        disc[5],
        disc[10],
        disc[11],
        disc[12],
        disc[13],
    )
    if ist[I_FIXED] or not ist[I_ANY]:
        fixed_rhs(P, y, U, s, OUT, r, z)
    elif ist[I_FILIPPOV]:
        k = 0
        for i in range(base.size):
            if sliding[i]:
                k += 1
        filippov_rhs(prm, dirs, base, sliding, Pst, idx, L_lo, L_up, k, y, U, s, OUT, r, z)
    else:
        sliding_rhs(prm, dirs, base, sliding, y, U, s, OUT, r, z)
