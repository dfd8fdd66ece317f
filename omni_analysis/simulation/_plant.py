"""Per-robot data and right-hand sides of the simulator (the hot path), and the impact map."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np

from ..model.dynamics import moving_frame_from_jacobian, moving_frame_matrices, wheel_jacobian
from ..model.parameters import RobotParameters


class _Plant:
    """Precomputed per-robot data and right-hand sides (the hot path)."""

    def __init__(self, robot: RobotParameters) -> None:
        self.p = robot
        self.N = robot.n_wheels
        self.n = 6 + self.N
        self.dirs = np.asarray(robot.directions)
        self.w = robot.sector_width
        self._fixed: dict[tuple[float, ...], Callable[..., np.ndarray]] = {}
        self._matrices: dict[tuple[float, ...], np.ndarray] = {}
        S = np.zeros((3, 3))
        S[0, 1], S[1, 0] = -1.0, 1.0
        self.mS = robot.m * S  # the Coriolis block of C2, per unit omega

    def radius_of_sector(self, s: int) -> float:
        return self.p.D_out if s % 2 == 0 else self.p.D_in

    def mode_matrix(self, radii: tuple[float, ...]) -> np.ndarray:
        """``P`` with ``d/dt (V, phi) = P @ [V, omega*V, u]`` for fixed radii (eqs. 7, 9)."""
        P = self._matrices.get(radii)
        if P is None:
            p, N = self.p, self.N
            M2, C2_0, B2 = moving_frame_matrices(p, radii, 0.0)
            Minv = np.linalg.inv(M2)
            P = np.zeros((3 + N, 6 + N))
            P[:3, :3] = -Minv @ C2_0
            P[:3, 3:6] = -Minv @ self.mS
            P[:3, 6:] = Minv @ B2
            P[3:, :3] = wheel_jacobian(p, radii) / p.R
            self._matrices[radii] = P
        return P

    def fixed_rhs(self, radii: tuple[float, ...]) -> Callable[..., np.ndarray]:
        """RHS of one mode, with everything precomputed (the hot path)."""
        cached = self._fixed.get(radii)
        if cached is not None:
            return cached
        P = self.mode_matrix(radii)
        N, n = self.N, self.n
        cos, sin, empty = math.cos, math.sin, np.empty
        z = np.empty(6 + N)

        def rhs(t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
            _, _, th, vx, vy, w = y[:6].tolist()
            z[:3] = y[3:6]
            z[3] = w * vx
            z[4] = w * vy
            z[5] = w * w
            z[6:] = u
            out = empty(n)
            out[3:] = P @ z
            c, s = cos(th), sin(th)
            out[0] = c * vx - s * vy
            out[1] = s * vx + c * vy
            out[2] = w
            return out

        self._fixed[radii] = rhs
        return rhs

    def equivalent_radii(self, y: np.ndarray, base: np.ndarray, sliding: np.ndarray) -> np.ndarray:
        """Contact radii with ``L* = -(d·v)/omega`` for the sliding wheels."""
        radii = base.copy()
        radii[sliding] = -(self.dirs[sliding] @ y[3:5]) / y[5]
        return radii

    def sliding_rhs(self, base: np.ndarray, sliding: np.ndarray) -> Callable[..., np.ndarray]:
        """RHS while some wheels slide: eq. (9) with the state-dependent ``L*`` of each.

        Trial stage points past a sliding exit may put ``L*`` outside ``[D_in, D_out]`` (or
        make it infinite when ``omega`` passes 0): eq. (9) is evaluated there without
        validation (its analytic continuation), and a non-finite value makes the integrator
        reject the step and try a shorter one.
        """
        p, n = self.p, self.n

        def rhs(t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
            with np.errstate(divide="ignore", invalid="ignore"):
                radii = self.equivalent_radii(y, base, sliding)
            out = np.empty(n)
            if not np.all(np.isfinite(radii)):
                out.fill(np.nan)
                return out
            V = y[3:6]
            M2, C2, B2 = moving_frame_from_jacobian(
                np.column_stack([self.dirs, radii]), float(V[2]), p
            )
            out[3:6] = np.linalg.solve(M2, B2 @ u - C2 @ V)
            _shaft_and_pose_rates(out, y, self.dirs, radii, sliding, p.R)
            return out

        return rhs

    def filippov_rhs(
        self, base: np.ndarray, sliding: np.ndarray, L_lo: np.ndarray, L_up: np.ndarray
    ) -> Callable[..., np.ndarray]:
        """RHS while some wheels slide, Filippov's way: the velocity rate is the convex
        (multilinear) combination of the corner modes' rates whose shaft rates cancel."""
        idx = np.nonzero(sliding)[0]
        k = idx.size
        corners = []
        for bits in itertools.product((0, 1), repeat=k):
            radii = base.copy()
            radii[idx] = np.where(np.array(bits) == 0, L_lo, L_up)
            corners.append(self.mode_matrix(tuple(radii.tolist()))[:3])
        P_st = np.array(corners)  # (2^k, 3, 6+N)
        bits_arr = np.array(list(itertools.product((0, 1), repeat=k)), dtype=bool)
        span = L_up - L_lo
        n, R = self.n, self.p.R

        def rhs(t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
            V = y[3:6]
            with np.errstate(divide="ignore", invalid="ignore"):
                radii = self.equivalent_radii(y, base, sliding)
            lam = (L_up - radii[idx]) / span  # weight of the lower sector's field
            weights = np.where(bits_arr, 1.0 - lam, lam).prod(axis=1)
            out = np.empty(n)
            out[3:6] = weights @ (P_st @ np.concatenate((V, V[2] * V, u)))
            _shaft_and_pose_rates(out, y, self.dirs, radii, sliding, R)
            return out

        return rhs


def _shaft_and_pose_rates(
    out: np.ndarray,
    y: np.ndarray,
    dirs: np.ndarray,
    radii: np.ndarray,
    sliding: np.ndarray,
    R: float,
) -> None:
    """Fill eq. (2)'s pose rates and eq. (7)'s shaft rates (zero for sliding wheels) in ``out``."""
    V = y[3:6]
    dphi = (dirs @ V[:2] + radii * V[2]) / R
    dphi[sliding] = 0.0
    out[6:] = dphi
    c, s = math.cos(y[2]), math.sin(y[2])
    out[0] = c * V[0] - s * V[1]
    out[1] = s * V[0] + c * V[1]
    out[2] = V[2]


def _impact(
    p: RobotParameters, radii_old: np.ndarray, radii_new: np.ndarray, V: np.ndarray
) -> np.ndarray:
    """Plastic impact at the new contact (docs/model.md §5)."""
    J_old = wheel_jacobian(p, radii_old)
    J_new = wheel_jacobian(p, radii_new)
    M2_new = moving_frame_matrices(p, radii_new, float(V[2])).M
    M1 = np.diag([p.m, p.m, p.Iv])
    return np.linalg.solve(M2_new, M1 @ V + p.p0 * J_new.T @ (J_old @ V))
