import numpy as np
import pytest

from dockctl.vehicle import (
    added_mass,
    mass_solve,
    mass_times,
    plant_params,
    rigid_body_mass,
    true_docking_theta,
    true_predock_theta,
)


def nominal():
    z = np.zeros(1)
    return plant_params(z, z, z)


def test_total_mass_matrix_is_symmetric_positive_definite():
    M = nominal().M[0]
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0.5


def test_rigid_body_coupling_is_minus_m_skew_rg():
    M_RB = rigid_body_mass()
    # -m S(r_g) with m = 15 kg, r_g = (0, 0, 0.04): [[0, 0.6, 0], [-0.6, 0, 0], [0, 0, 0]]
    np.testing.assert_allclose(M_RB[:3, 3:], [[0, 0.6, 0], [-0.6, 0, 0], [0, 0, 0]])
    np.testing.assert_allclose(added_mass()[3:, 3:].diagonal(), [0.2, 0.5, 0.5])


def test_reduced_model_parameters_match_table_1():
    p = nominal()
    np.testing.assert_allclose(true_predock_theta(p)[0], [21, 33, 8, 1.0, -12, 3])
    np.testing.assert_allclose(true_docking_theta(p)[0], [21, 8, 0.9, 4, 1.5, 29, 33, 30])


@pytest.mark.parametrize("me, ae, de", [(0.1, 0.0, 0.0), (0.0, -0.2, 0.3)])
def test_dispersion_scales_the_right_matrices(me, ae, de):
    p = plant_params(np.array([me]), np.array([ae]), np.array([de]))
    np.testing.assert_allclose(p.M[0], (1 + me) * rigid_body_mass() + (1 + ae) * added_mass())
    np.testing.assert_allclose(p.D[0, 0], 8 * (1 + de))
    np.testing.assert_allclose(
        mass_solve(p, p.M[0].T[:, :, None].reshape(6, 6)), np.eye(6), atol=1e-12
    )


def test_joint_diagonalisation_gives_every_case_its_own_mass_matrix():
    rng = np.random.default_rng(0)
    n = 50
    p = plant_params(rng.uniform(-0.3, 0.3, n), rng.uniform(-0.5, 0.5, n), np.zeros(n))
    f = rng.normal(size=(6, n))
    np.testing.assert_allclose(
        mass_solve(p, f).T, np.linalg.solve(p.M, f.T[..., None])[..., 0], rtol=1e-12, atol=1e-14
    )
    np.testing.assert_allclose(mass_times(p, f).T, np.einsum("nij,nj->ni", p.M, f.T), rtol=1e-12)
