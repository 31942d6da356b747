import numpy as np
import pytest

from dockctl.sim.vehicle import (
    added_mass,
    damping,
    mass_matrix,
    rigid_body_mass,
    true_docking_theta,
    true_predock_theta,
)


def test_total_mass_matrix_is_symmetric_positive_definite():
    M = mass_matrix()
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0.5


def test_rigid_body_coupling_is_minus_m_skew_rg():
    M_RB = rigid_body_mass()
    # -m S(r_g) with m = 15 kg, r_g = (0, 0, 0.04): [[0, 0.6, 0], [-0.6, 0, 0], [0, 0, 0]]
    np.testing.assert_allclose(M_RB[:3, 3:], [[0, 0.6, 0], [-0.6, 0, 0], [0, 0, 0]])
    np.testing.assert_allclose(added_mass()[3:, 3:].diagonal(), [0.2, 0.5, 0.5])


def test_reduced_model_parameters_match_table_1():
    M, D = mass_matrix(), damping()
    np.testing.assert_allclose(true_predock_theta(M, D), [21, 33, 8, 1.0, -12, 3])
    np.testing.assert_allclose(true_docking_theta(M, D), [21, 8, 0.9, 4, 1.5, 29, 33, 30])


@pytest.mark.parametrize("me, ae, de", [(0.1, 0.0, 0.0), (0.0, -0.2, 0.3)])
def test_dispersion_scales_the_right_matrices(me, ae, de):
    np.testing.assert_allclose(
        mass_matrix(me, ae), (1 + me) * rigid_body_mass() + (1 + ae) * added_mass()
    )
    assert damping(de)[0] == pytest.approx(8 * (1 + de))
