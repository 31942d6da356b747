import numpy as np

from dockctl.sim.frames import rot_zyx, wrap
from dockctl.sim.plant import coriolis, kinetic_energy, rhs, rk4_step
from dockctl.vehicle import plant_params

rng = np.random.default_rng(42)


def batch(n, dispersed=False):
    e = rng.uniform(-0.2, 0.2, n) if dispersed else np.zeros(n)
    return plant_params(e, e[::-1].copy(), e)


def test_wrap_maps_into_half_open_interval():
    a = np.array([-3 * np.pi, -np.pi, 0.0, np.pi, 2 * np.pi + 0.1, 7.0])
    w = wrap(a)
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    assert w[1] == np.pi and w[3] == np.pi


def test_rotation_is_orthonormal_and_matches_zyx_product():
    phi, th, psi = rng.uniform(-1, 1, (3, 20))
    R = rot_zyx(phi, th, psi)
    np.testing.assert_allclose(
        R @ R.transpose(0, 2, 1), np.broadcast_to(np.eye(3), R.shape), atol=1e-12
    )
    i = 3
    c, s = np.cos, np.sin
    Rz = np.array([[c(psi[i]), -s(psi[i]), 0], [s(psi[i]), c(psi[i]), 0], [0, 0, 1]])
    Ry = np.array([[c(th[i]), 0, s(th[i])], [0, 1, 0], [-s(th[i]), 0, c(th[i])]])
    Rx = np.array([[1, 0, 0], [0, c(phi[i]), -s(phi[i])], [0, s(phi[i]), c(phi[i])]])
    np.testing.assert_allclose(R[i], Rz @ Ry @ Rx, atol=1e-12)


def test_coriolis_does_no_work():
    for dispersed in (False, True):
        p = batch(200, dispersed)
        nu = rng.normal(size=(200, 6))
        power = np.einsum("ni,ni->n", nu, coriolis(p, nu))
        assert np.abs(power).max() < 1e-12 * np.abs(nu).max() ** 3 * 100


def test_kinetic_energy_never_increases_without_thrust_current_or_restoring():
    n = 20
    p = batch(n, dispersed=True)._replace(zg_W=np.zeros(n))
    x = np.zeros((n, 12))
    x[:, 3:6] = rng.uniform(-0.3, 0.3, (n, 3))
    x[:, 6:] = rng.normal(scale=0.5, size=(n, 6))
    tau, v_c = np.zeros((n, 6)), np.zeros((n, 3))
    T = [kinetic_energy(p.M, x[:, 6:])]
    for _ in range(500):
        x = rk4_step(x, tau, p, v_c, np.full(n, 0.01))
        T.append(kinetic_energy(p.M, x[:, 6:]))
    dT = np.diff(np.array(T), axis=0)
    assert dT.max() <= 1e-12
    assert T[-1].max() < 0.5 * T[0].min()  # and damping actually dissipates


def test_current_drifts_a_vehicle_at_rest_with_the_water():
    p = batch(1)
    x = np.zeros((1, 12))
    v_c = np.array([[0.3, -0.1, 0.0]])
    xd = rhs(x, np.zeros((1, 6)), p, v_c)
    np.testing.assert_allclose(xd[0, :3], v_c[0])
    np.testing.assert_allclose(xd[0, 6:], 0.0, atol=1e-15)


def test_restoring_moment_rights_a_rolled_vehicle():
    p = batch(1)
    x = np.zeros((1, 12))
    x[0, 3] = 0.2
    xd = rhs(x, np.zeros((1, 6)), p, np.zeros((1, 3)))
    assert xd[0, 9] < 0  # p_dot opposes the roll


def test_rk4_is_fourth_order():
    p = batch(1)
    x0 = np.zeros((1, 12))
    x0[0, 6:] = [1.0, 0.2, 0.1, 0.3, -0.2, 0.5]
    tau = np.array([[10.0, 0, 5.0, 1.0, 0, 2.0]])

    def run(dt):
        x = x0
        for _ in range(round(2.0 / dt)):
            x = rk4_step(x, tau, p, np.zeros((1, 3)), np.array([dt]))
        return x

    ref = run(0.0025)
    e1 = np.abs(run(0.04) - ref).max()
    e2 = np.abs(run(0.02) - ref).max()
    assert 12 < e1 / e2 < 20  # 2^4 = 16
