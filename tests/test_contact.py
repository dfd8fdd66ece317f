"""Contact sectors (docs/model.md §3) and the Table I mode order."""

import math

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from omni_analysis import (
    RobotParameters,
    contact_mode,
    contact_modes,
    contact_radius,
    mode_index,
    sector_index,
    switching_angle,
)
from omni_analysis.model.contact import MAX_SHAFT_ANGLE

P = RobotParameters.paper()
IN, OUT = P.D_in, P.D_out

# Table I of the paper, written out: (L1, L2, L3) for modes 1..8.
TABLE_I = [
    (IN, IN, IN),
    (IN, IN, OUT),
    (IN, OUT, IN),
    (IN, OUT, OUT),
    (OUT, IN, IN),
    (OUT, IN, OUT),
    (OUT, OUT, IN),
    (OUT, OUT, OUT),
]


def test_table_one_order():
    modes = contact_modes(P)
    assert [m.index for m in modes] == list(range(1, 9))
    assert [m.radii for m in modes] == TABLE_I
    for m in modes:
        assert mode_index(m.outer) == m.index
        assert contact_mode(P, m.index) is m
        assert contact_mode(P, f"mode:{m.index}") is m
    assert modes[2].label == "mode 3 (in, out, in)"


def test_four_wheels_sixteen_modes():
    p4 = RobotParameters.paper(psi=np.deg2rad([0, 90, 180, 270]))
    modes = contact_modes(p4)
    assert len(modes) == 16
    assert modes[0].radii == (IN,) * 4 and modes[-1].radii == (OUT,) * 4
    assert modes[5].outer == (False, True, False, True)  # 6 = 1 + 0b0101
    assert len({m.outer for m in modes}) == 16


# (angle, expected radius): the paper's half-open sectors, right ends closed. The switching
# angles are the floats (k + 1/2) * (pi/4); 3*pi/8 and 13*pi/8 below are those same floats.
BOUNDARY_CASES = [
    (0.0, OUT),
    (math.pi / 8, OUT),  # closed right end of (-pi/8, pi/8]
    (math.nextafter(math.pi / 8, 4), IN),
    (3 * math.pi / 8, IN),  # closed right end of (pi/8, 3pi/8]
    (math.nextafter(3 * math.pi / 8, 4), OUT),
    (math.pi / 4, IN),
    (math.pi / 2, OUT),
    (-math.pi / 8, IN),  # right end of (-3pi/8, -pi/8]: inner
    (math.nextafter(-math.pi / 8, 0), OUT),
    (-3 * math.pi / 8, OUT),  # right end of (-5pi/8, -3pi/8]: outer
    (-math.pi / 4, IN),
    (-math.pi / 2, OUT),
    (-3 * math.pi / 4, IN),
    (2 * math.pi + math.pi / 8, OUT),
    (2 * math.pi + math.pi / 8 + 1e-9, IN),
    (-100.5 * (math.pi / 4), IN),  # bottom end of even sector -100 = top of sector -101
    (math.nextafter(-100.5 * (math.pi / 4), 0), OUT),
    (13 * math.pi / 8, OUT),  # pi/8 + 3pi/2: right end of an outer sector
    (math.nextafter(13 * math.pi / 8, 9), IN),
]


@pytest.mark.parametrize(("phi", "expected"), BOUNDARY_CASES)
def test_sector_boundaries(phi, expected):
    assert float(contact_radius(P, phi)) == expected


def test_contact_radius_matches_paper_inequalities_on_a_fine_grid():
    # Independent implementation straight from the paper's inequality (n over a range).
    phi = np.linspace(-7.0, 7.0, 20001)
    expected = np.empty_like(phi)
    for j, a in enumerate(phi):
        found = []
        for k in range(-10, 11):
            if -math.pi / 8 + k * math.pi / 2 < a <= math.pi / 8 + k * math.pi / 2:
                found.append(OUT)
            if math.pi / 8 + k * math.pi / 2 < a <= 3 * math.pi / 8 + k * math.pi / 2:
                found.append(IN)
        assert len(found) == 1
        expected[j] = found[0]
    assert_array_equal(contact_radius(P, phi), expected)


def test_vectorised_shape_and_switching_angles():
    phi = np.zeros((2, 3, 4))
    assert contact_radius(P, phi).shape == (2, 3, 4)
    s = sector_index(P, [0.0, 0.5, -0.5, 1.2])
    assert s.tolist() == [0, 1, -1, 2]
    np.testing.assert_allclose(switching_angle(P, s, +1), (s + 0.5) * math.pi / 4)
    np.testing.assert_allclose(switching_angle(P, 0, -1), -math.pi / 8)
    # Eight switches per turn: radius changes 8 times on (0, 2 pi].
    grid = np.linspace(1e-6, 2 * math.pi, 100001)
    assert np.count_nonzero(np.diff(contact_radius(P, grid))) == 8


@pytest.mark.parametrize("spt", [2, 4, 6, 12])
def test_other_switch_counts(spt):
    p = RobotParameters.paper(switches_per_turn=spt)
    grid = np.linspace(1e-6, 2 * math.pi - 1e-6, 200001)
    assert np.count_nonzero(np.diff(contact_radius(p, grid))) == spt
    assert float(contact_radius(p, 0.0)) == OUT
    assert float(contact_radius(p, math.pi / spt)) == OUT
    assert float(contact_radius(p, math.pi / spt + 1e-9)) == IN


def test_bad_inputs():
    with pytest.raises(ValueError, match="wheel angles phi must be finite"):
        contact_radius(P, [0.0, math.nan])
    with pytest.raises(ValueError, match=r"mode number must be in 1\.\.8; got 9"):
        contact_mode(P, 9)
    with pytest.raises(ValueError, match=r"mode number must be in 1\.\.8; got 0"):
        contact_mode(P, 0)
    with pytest.raises(ValueError, match="must look like 'mode:3'"):
        contact_mode(P, "third")
    with pytest.raises(ValueError, match="must look like 'mode:3'"):
        contact_mode(P, "mode:x")
    with pytest.raises(ValueError, match="must be an int"):
        contact_mode(P, 2.0)  # type: ignore[arg-type]
    other = contact_modes(RobotParameters.paper(D_in=0.1))[0]
    with pytest.raises(ValueError, match="is not a contact mode of these parameters"):
        contact_mode(P, other)
    with pytest.raises(ValueError, match="robot must be a RobotParameters"):
        contact_modes({"m": 1})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="side must be -1 or"):
        switching_angle(P, 0, 0)


@pytest.mark.parametrize("phi", [1e300, -1e16, 2e9, [0.0, 1e12]])
def test_huge_shaft_angles_rejected(phi):
    """sector_index(1e300) overflowed int64; beyond ~1e15 rad a
    double cannot resolve the sector at all."""
    p = RobotParameters.paper()
    with pytest.raises(ValueError, match="reduce them modulo 2\\*pi"):
        sector_index(p, phi)
    with pytest.raises(ValueError, match="reduce them modulo"):
        contact_radius(p, phi)


def test_largest_accepted_shaft_angle_is_resolved():
    p = RobotParameters.paper()
    w = p.sector_width
    phi = MAX_SHAFT_ANGLE
    s = int(sector_index(p, phi))
    assert (s - 0.5) * w < phi <= (s + 0.5) * w
    assert np.spacing(phi) < 1e-6 * w
