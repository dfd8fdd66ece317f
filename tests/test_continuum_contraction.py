"""Contraction for every contact radius in [D_in, D_out] (Finsler LMIs at the vertices of
the radius polytope), checked here by other means."""

import numpy as np
import pytest

import omni_analysis as oa
from omni_analysis.certify import contraction_certificate
from omni_analysis.certify.continuum import MAX_CONTINUUM_WHEELS, continuum_contraction
from omni_analysis.lmi import default_box
from omni_analysis.model.velocity_box import VelocityBox, jacobian

from .helpers import random_design

P_PAPER = oa.RobotParameters.paper()


@pytest.fixture(scope="module")
def certificates():
    box = default_box(P_PAPER)
    return (
        contraction_certificate(P_PAPER, box, which="continuum"),
        contraction_certificate(P_PAPER, box, which="modes"),
    )


def test_every_radius_set_contracts_at_random_points_of_the_box(certificates):
    """The conclusion in the original coordinates, at radii between the corners (which the
    corners' certificate does not cover) and velocities anywhere in the box."""
    cont, _ = certificates
    assert cont.verified and cont.multiplier is not None
    box, P, rate = cont.box, cont.P, cont.decay_rate
    rng = np.random.default_rng(0)
    for _ in range(3000):
        L = rng.uniform(P_PAPER.D_in, P_PAPER.D_out, 3)
        V = rng.uniform(-1.0, 1.0, 3) * [box.v_bar, box.v_bar, box.w_bar]
        A = jacobian(P_PAPER, tuple(L), V)
        assert np.linalg.eigvalsh(A.T @ P + P @ A + 2.0 * rate * P)[-1] < 0.0


def test_the_continuum_rate_is_at_most_the_corners_and_close_to_it(certificates):
    cont, modes = certificates
    assert 0.0 < cont.decay_rate <= modes.decay_rate
    assert cont.decay_rate > 0.9 * modes.decay_rate
    assert "equivalent radius" in cont.proves and cont.n_vertices == 2**4 * 8


def test_a_box_too_large_for_any_rate_is_not_certified():
    """Far beyond the corners' largest certified box nothing contracts: no rate, not
    verified (the search does not invent one)."""
    rate, P, *_rest = continuum_contraction(
        P_PAPER, VelocityBox(400.0, 900.0), upper=10.0, tol=1e-2
    )
    assert rate == -np.inf and P is None


def test_more_wheels_than_the_limit_are_refused_by_name():
    robot = random_design(np.random.default_rng(1), MAX_CONTINUUM_WHEELS + 1)
    with pytest.raises(ValueError, match="MAX_CONTINUUM_WHEELS"):
        continuum_contraction(robot, VelocityBox(0.5, 1.0), upper=10.0)


def test_the_largest_box_search_refuses_the_continuum_by_name():
    from omni_analysis.certify import largest_certified_box

    with pytest.raises(ValueError, match="which='modes' or 'average'"):
        largest_certified_box(P_PAPER, which="continuum")
