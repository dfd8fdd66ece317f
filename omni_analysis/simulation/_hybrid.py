"""Discrete state of the simulated model: sectors, sliding wheels and the event rows."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.contact import mode_index
from ._plant import _Plant

# Kinds of event row: a sector's upper and lower end; a sliding wheel's exit below and above.
_UP, _LO, _EXIT_LO, _EXIT_UP = range(4)


class _Hybrid:
    """Discrete state of the detailed model: each wheel's sector, or the surface it slides on."""

    def __init__(self, plant: _Plant, sectors: np.ndarray, sliding_model: str) -> None:
        self.plant = plant
        self.sliding_model = sliding_model
        self.sectors = [int(s) for s in sectors]
        self.sliding: list[int | None] = [None] * plant.N  # lower sector while sliding
        self.width = plant.n  # columns of the event rows: the plant's states, or more
        self.rebuild()

    def set_width(self, width: int) -> None:
        """Event rows over an augmented state (the plant's, then a controller's)."""
        self.width = width
        self.rebuild()

    # ------------------------------------------------------------------ views
    # (valid from one rebuild() to the next: the event handler changes sectors and sliding,
    # then calls rebuild())
    def base_radii(self) -> np.ndarray:
        return np.array([self.plant.radius_of_sector(s) for s in self.sectors])

    def sliding_mask(self) -> np.ndarray:
        return np.array([s is not None for s in self.sliding])

    def mode(self) -> int:
        return self._mode

    def radii_at(self, y: np.ndarray) -> np.ndarray:
        if self._any_sliding:
            return self.plant.equivalent_radii(y, self._base, self._mask)
        return self._base

    def rebuild(self) -> None:
        plant = self.plant
        mask = self.sliding_mask()
        base = self.base_radii()
        self._mask, self._base, self._any_sliding = mask, base, bool(mask.any())
        self._mode = 0 if self._any_sliding else mode_index([s % 2 == 0 for s in self.sectors])
        if mask.any() and self.sliding_model == "filippov":
            lows = [s for s in self.sliding if s is not None]
            L_lo = np.array([plant.radius_of_sector(s) for s in lows])
            L_up = np.array([plant.radius_of_sector(s + 1) for s in lows])
            self.rhs = plant.filippov_rhs(base, mask, L_lo, L_up)
        elif mask.any():
            self.rhs = plant.sliding_rhs(base, mask)
        else:
            self.rhs = plant.fixed_rhs(tuple(base))
        rows, offs, meta = [], [], []
        w = plant.w
        for i in range(plant.N):
            lower = self.sliding[i]
            if lower is None:
                s = self.sectors[i]
                g = np.zeros(self.width)
                g[6 + i] = -1.0
                rows.append(g)
                offs.append((s + 0.5) * w)
                meta.append((i, _UP))
                g = np.zeros(self.width)
                g[6 + i] = 1.0
                rows.append(g)
                offs.append(-(s - 0.5) * w)
                meta.append((i, _LO))
            else:
                r_lo = plant.radius_of_sector(lower)
                r_up = plant.radius_of_sector(lower + 1)
                g = np.zeros(self.width)
                g[3:5], g[5] = plant.dirs[i], r_lo
                rows.append(g)
                offs.append(0.0)
                meta.append((i, _EXIT_LO))
                g = np.zeros(self.width)
                g[3:5], g[5] = -plant.dirs[i], -r_up
                rows.append(g)
                offs.append(0.0)
                meta.append((i, _EXIT_UP))
        self.G = np.array(rows)
        self.g0 = np.array(offs)
        self.meta = meta
        self.exit_rows = np.array([kind in (_EXIT_LO, _EXIT_UP) for _, kind in meta], dtype=bool)


class _FixedModel:
    """A model without events (the average model or one fixed mode)."""

    def __init__(self, plant: _Plant, radii: tuple[float, ...], index: int) -> None:
        self.rhs = plant.fixed_rhs(radii)
        self._radii = np.array(radii)
        self._mode = index
        self.G = np.zeros((0, plant.n))
        self.g0 = np.zeros(0)
        self.meta: list[tuple[int, int]] = []
        self.exit_rows = np.zeros(0, dtype=bool)

    def set_width(self, width: int) -> None:
        """Event rows (none) over an augmented state."""
        self.G = np.zeros((0, width))

    def mode(self) -> int:
        return self._mode

    def radii_at(self, y: np.ndarray) -> np.ndarray:
        return self._radii


@dataclass(frozen=True)
class ModelSpec:
    """Which model a simulation integrates, before building its discrete state.

    Attributes
    ----------
    label : str
        ``"detailed"``, ``"average"`` or ``"mode:K"``.
    sectors : ndarray or None
        Initial sector of each wheel (the detailed model).
    radii : tuple of float or None
        Contact radii of a fixed model.
    index : int
        Table I mode reported for a fixed model (0 for the average model).
    sliding_model : str
        ``"equivalent"`` or ``"filippov"``.
    """

    label: str
    sectors: np.ndarray | None
    radii: tuple[float, ...] | None
    index: int
    sliding_model: str

    def build(self, plant: _Plant) -> _Hybrid | _FixedModel:
        """The interpreted core's discrete state of this model.

        Parameters
        ----------
        plant : _Plant
            The robot.

        Returns
        -------
        _Hybrid or _FixedModel
            Ready to integrate.
        """
        if self.sectors is not None:
            return _Hybrid(plant, self.sectors, self.sliding_model)
        assert self.radii is not None
        return _FixedModel(plant, self.radii, self.index)
