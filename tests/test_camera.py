import numpy as np
import pytest

from dockctl.scenario import Scenario
from dockctl.sim import camera, docking
from dockctl.sim.frames import rot_zyx
from dockctl.sim.mission import _Loop, _measure_visual_error, _reference_image, build_batch

rng = np.random.default_rng(7)


def batch(n, **camera_fields):
    return build_batch([Scenario(camera=camera_fields)] * n, range(n))


def random_states(b, n, h_range=(0.3, 3.0)):
    h = rng.uniform(*h_range, n)
    x = np.zeros((n, 12))
    x[:, 0] = rng.uniform(-0.3, 0.3, n)
    x[:, 1] = rng.uniform(-0.3, 0.3, n)
    x[:, 2] = b.platform[:, 2] - h
    x[:, 3:5] = rng.uniform(-0.25, 0.25, (n, 2))
    return x


def measure(b, x, psi_ref, noise=None):
    idx = np.arange(b.n)
    ref_uv, ref_vis = _reference_image(b, idx, psi_ref)
    s = _Loop.start(b)
    return _measure_visual_error(b, idx, x, ref_uv, ref_vis, noise, s.seen_cache, s.ref_cache, True)


def geometric(b, x):
    R = rot_zyx(x[:, 3], x[:, 4], x[:, 5])
    P = np.matmul((b.platform - x[:, :3])[:, None, :], R)[:, 0, :]
    return docking.geometric_error(P, b.Z_r)


def test_noise_free_camera_error_equals_geometric_error():
    n = 500
    b = batch(n)
    x = random_states(b, n)
    psi_ref = rng.uniform(-np.pi, np.pi, n)
    x[:, 5] = psi_ref + rng.uniform(-0.3, 0.3, n)
    e, seen, n_vis, residual = measure(b, x, psi_ref)
    assert seen.mean() > 0.9
    np.testing.assert_allclose(e[seen], geometric(b, x)[seen], rtol=0, atol=1e-9)
    assert residual[seen].max() < 1e-9
    assert (n_vis[seen] >= 4).all()


def test_error_is_zero_at_reference_and_z_r_on_the_platform():
    b = batch(1)
    x = np.zeros((1, 12))
    x[0, 2] = b.z_dp[0]
    e, seen, _, _ = measure(b, x, np.zeros(1))
    assert seen[0]
    np.testing.assert_allclose(e[0], [0, 0, 0], atol=1e-12)
    # a level camera 1 m above the centre: e = (0, 0, Z_r - 1)
    x[0, 2] = b.platform[0, 2] - 1.0
    e, _, _, _ = measure(b, x, np.zeros(1))
    np.testing.assert_allclose(e[0], [0, 0, 2.0], atol=1e-9)


def test_pixel_noise_gives_small_errors_and_a_residual():
    n = 200
    b = batch(n, pixel_noise_px=1.0)
    x = random_states(b, n, (1.0, 3.0))
    noise = rng.standard_normal((2, b.cam.points_n.shape[2], n))
    e, seen, _, residual = measure(b, x, np.zeros(n), noise)
    err = np.abs(e - geometric(b, x))[seen]
    assert 0 < np.median(err) < 0.02
    assert 0.3 < np.median(residual[seen]) < 1.5


@pytest.mark.parametrize(
    "points, expected",
    [
        ([(0, 0), (1, 0), (0, 1), (1, 1)], True),
        ([(0, 0), (1, 0), (2, 0), (3, 0)], False),  # one row of the grid
        ([(0, 0), (1, 0), (2, 0), (0, 1)], False),  # a line plus one point
        ([(0, 0), (1, 0), (2, 0), (0, 1), (2, 1)], True),
        ([(0, 0), (1, 0), (0, 1)], False),  # too few
        ([(0, 0), (2, 0), (1, 0), (1, 1), (1, 2)], True),  # two crossing lines
    ],
)
def test_general_position(points, expected):
    pts = np.zeros((1, 6, 2))
    pts[0, : len(points)] = points
    w = np.zeros((1, 6))
    w[0, : len(points)] = 1
    assert camera.general_position(camera.plane_features(pts), w)[0] == expected


def test_middle_singular_value_matches_svd():
    H = rng.normal(size=(300, 3, 3))
    H[:5] = np.eye(3)  # the reference pose: all three singular values equal
    s = np.linalg.svd(H, compute_uv=False)[:, 1]
    np.testing.assert_allclose(camera.middle_singular_value(H.transpose(1, 2, 0)), s, rtol=1e-9)


def test_pattern_has_grid_and_nested_square():
    pts = camera.pattern_points(3, 0.8, 0.12)
    assert pts.shape == (13, 2)
    assert np.abs(pts).max() == pytest.approx(0.4)
    assert len(camera.pattern_points(3, 0.8, 0.0)) == 9


def test_outer_grid_leaves_the_view_low_down():
    b = batch(1, pattern={"nested_side_m": 0.0})
    x = np.zeros((1, 12))
    x[0, 2] = b.platform[0, 2] - 0.45  # 0.45 m above: only the middle row stays in view
    _, seen, n_vis, _ = measure(b, x, np.zeros(1))
    assert not seen[0] and n_vis[0] == 3
