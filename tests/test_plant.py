import numpy as np
import pytest

from dockctl.campaign.scenario import Scenario
from dockctl.sim.core.frames import rot_zyx, wrap
from dockctl.sim.core.plant import coriolis, kinetic_energy, rhs, rk4_step
from dockctl.sim.pack import pack

rng = np.random.default_rng(42)


def constants(dispersed=False, **fields):
    e = rng.uniform(-0.2, 0.2, 3) if dispersed else np.zeros(3)
    vehicle = dict(
        zip(("mass_error", "added_mass_error", "damping_error"), e.tolist(), strict=True)
    )
    c = pack([Scenario(vehicle=vehicle)])[0]
    for k, v in fields.items():
        c[k] = v
    return c


def step(x, tau, c, dt):
    out = np.empty(12)
    rk4_step(x, tau, c["v_c_n"], c, dt, np.empty((6, 12)), out)
    return out


def x_dot(x, tau, c):
    out = np.empty(12)
    rhs(x, tau, c["v_c_n"], c, out)
    return out


def test_wrap_maps_into_half_open_interval():
    a = [-3 * np.pi, -np.pi, 0.0, np.pi, 2 * np.pi + 0.1, 7.0]
    w = np.array([wrap(v) for v in a])
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    assert w[1] == np.pi and w[3] == np.pi


def test_rotation_is_orthonormal_and_matches_zyx_product():
    c, s = np.cos, np.sin
    for phi, th, psi in rng.uniform(-1, 1, (20, 3)):
        R = np.empty((3, 3))
        rot_zyx(phi, th, psi, R)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        Rz = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
        Ry = np.array([[c(th), 0, s(th)], [0, 1, 0], [-s(th), 0, c(th)]])
        Rx = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
        np.testing.assert_allclose(R, Rz @ Ry @ Rx, atol=1e-12)


def test_mass_matrix_inverse_is_packed_with_it():
    c = constants(dispersed=True)
    np.testing.assert_allclose(c["M"] @ c["M_inv"], np.eye(6), atol=1e-12)


def test_coriolis_does_no_work():
    for dispersed in (False, True):
        M = constants(dispersed)["M"]
        for nu in rng.normal(size=(200, 6)):
            out = np.empty(6)
            coriolis(M, nu, out)
            assert abs(nu @ out) < 1e-12 * np.abs(nu).max() ** 3 * 100


@pytest.mark.slow
def test_kinetic_energy_never_increases_without_thrust_current_or_restoring():
    for _ in range(20):
        c = constants(dispersed=True, zg_W=0.0)
        x = np.zeros(12)
        x[3:6] = rng.uniform(-0.3, 0.3, 3)
        x[6:] = rng.normal(scale=0.5, size=6)
        T = [kinetic_energy(c["M"], x[6:])]
        for _ in range(500):
            x = step(x, np.zeros(6), c, 0.01)
            T.append(kinetic_energy(c["M"], x[6:]))
        assert np.diff(T).max() <= 1e-12
        assert T[-1] < 0.5 * T[0]  # and damping actually dissipates


def test_current_drifts_a_vehicle_at_rest_with_the_water():
    c = constants(v_c_n=(0.3, -0.1, 0.0))
    xd = x_dot(np.zeros(12), np.zeros(6), c)
    np.testing.assert_allclose(xd[:3], [0.3, -0.1, 0.0])
    np.testing.assert_allclose(xd[6:], 0.0, atol=1e-15)


def test_restoring_moment_rights_a_rolled_vehicle():
    x = np.zeros(12)
    x[3] = 0.2
    assert x_dot(x, np.zeros(6), constants())[9] < 0  # p_dot opposes the roll


def test_rk4_is_fourth_order():
    c = constants()
    x0 = np.zeros(12)
    x0[6:] = [1.0, 0.2, 0.1, 0.3, -0.2, 0.5]
    tau = np.array([10.0, 0, 5.0, 1.0, 0, 2.0])

    def run(dt):
        x = x0
        for _ in range(round(2.0 / dt)):
            x = step(x, tau, c, dt)
        return x

    ref = run(0.0025)
    e1 = np.abs(run(0.04) - ref).max()
    e2 = np.abs(run(0.02) - ref).max()
    assert 12 < e1 / e2 < 20  # 2^4 = 16


def test_rhs_matches_the_matrix_form_of_model_md():
    """M nu_dot = tau - C(nu) nu - D nu - g(eta), eta_dot = J(eta)(nu_r + nu_c), written out
    with numpy matrices as model.md sec. 2 states them."""
    c = constants(dispersed=True, v_c_n=(0.2, -0.3, 0.0))
    M, D = c["M"], np.diag(c["D"])
    for _ in range(20):
        x = np.concatenate([rng.normal(size=3), rng.uniform(-0.5, 0.5, 3), rng.normal(size=6)])
        tau = rng.normal(scale=5, size=6)
        phi, th, psi = x[3:6]
        R = np.empty((3, 3))
        rot_zyx(phi, th, psi, R)
        T = np.array(
            [
                [1, np.sin(phi) * np.tan(th), np.cos(phi) * np.tan(th)],
                [0, np.cos(phi), -np.sin(phi)],
                [0, np.sin(phi) / np.cos(th), np.cos(phi) / np.cos(th)],
            ]
        )
        nu = x[6:]
        nu_c = np.concatenate([R.T @ c["v_c_n"], np.zeros(3)])
        eta_dot = np.concatenate([R @ (nu + nu_c)[:3], T @ nu[3:]])
        a = M @ nu
        C_nu = np.concatenate(
            [np.cross(nu[3:], a[:3]), np.cross(nu[:3], a[:3]) + np.cross(nu[3:], a[3:])]
        )
        g = c["zg_W"] * np.array([0, 0, 0, np.cos(th) * np.sin(phi), np.sin(th), 0])
        nu_dot = np.linalg.solve(M, tau - C_nu - D @ nu - g)
        np.testing.assert_allclose(
            x_dot(x, tau, c), np.concatenate([eta_dot, nu_dot]), rtol=1e-12, atol=1e-13
        )
