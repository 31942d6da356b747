import numpy as np
import pytest

from dockctl.campaign.camera import pattern_points
from dockctl.campaign.scenario import Scenario
from dockctl.sim.core import camera, docking
from dockctl.sim.core.frames import rot_zyx
from dockctl.sim.core.layout import PMAX, SIGNALS, STATE
from dockctl.sim.core.phases import reference_image
from dockctl.sim.pack import pack

rng = np.random.default_rng(7)

NO_CAMERA = np.zeros(4, np.int64)  # the hooks of a case without a rendered camera


def constants(**camera_fields):
    return pack([Scenario(camera=camera_fields)])[0]


def random_state(c, h_range=(0.3, 3.0)):
    x = np.zeros(12)
    x[0], x[1] = rng.uniform(-0.3, 0.3, 2)
    x[2] = c["platform"][2] - rng.uniform(*h_range)
    x[3:5] = rng.uniform(-0.25, 0.25, 2)
    return x


def measure(c, x, psi_ref, noise=None, occluded=None):
    """(e, seen, visible count, residual [px]) of one camera frame from the true pose x,
    with the pattern points occluded (PMAX,) hidden."""
    s, sig = np.zeros(1, STATE)[0], np.zeros(1, SIGNALS)[0]
    s["psi_ref"] = psi_ref
    reference_image(c, s)
    s["x"] = x
    if occluded is not None:
        s["occluded"] = occluded
    rot_zyx(*x[3:6], sig["R_true"])
    noise = np.zeros((0, 2)) if noise is None else noise
    seen = camera.frame(c, s, sig, noise, np.zeros(0), True, NO_CAMERA)
    return s["e"].copy(), seen, int(sig["n_vis"]), float(sig["residual"])


def geometric(c, x):
    R, e = np.empty((3, 3)), np.empty(3)
    rot_zyx(*x[3:6], R)
    docking.geometric_error(c, x, R, e)
    return e


def test_noise_free_camera_error_equals_geometric_error():
    c = constants()
    seen_count = 0
    for _ in range(300):
        x = random_state(c)
        psi_ref = rng.uniform(-np.pi, np.pi)
        x[5] = psi_ref + rng.uniform(-0.3, 0.3)
        e, seen, n_vis, residual = measure(c, x, psi_ref)
        if seen:
            seen_count += 1
            np.testing.assert_allclose(e, geometric(c, x), rtol=0, atol=1e-9)
            assert residual < 1e-9 and n_vis >= 4
    assert seen_count > 0.9 * 300


def test_error_is_zero_at_reference_and_z_r_on_the_platform():
    c = constants()
    x = np.zeros(12)
    x[2] = c["z_dp"]
    e, seen, _, _ = measure(c, x, 0.0)
    assert seen
    np.testing.assert_allclose(e, [0, 0, 0], atol=1e-12)
    # a level camera 1 m above the centre: e = (0, 0, Z_r - 1)
    x[2] = c["platform"][2] - 1.0
    e, _, _, _ = measure(c, x, 0.0)
    np.testing.assert_allclose(e, [0, 0, 2.0], atol=1e-9)


def test_pixel_noise_gives_small_errors_and_a_residual():
    c = constants(pixel_noise_px=1.0)
    errors, residuals = [], []
    for _ in range(200):
        x = random_state(c, (1.0, 3.0))
        e, seen, _, residual = measure(c, x, 0.0, rng.standard_normal((PMAX, 2)))
        if seen:
            errors.append(np.abs(e - geometric(c, x)))
            residuals.append(residual)
    assert 0 < np.median(errors) < 0.02
    assert 0.3 < np.median(residuals) < 1.5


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
    c = constants()
    c["pattern"][:] = 0.0
    c["pattern"][: len(points)] = points
    c["n_points"] = 6
    w = np.zeros(PMAX, np.uint8)
    w[: len(points)] = 1
    assert camera.general_position(c, w) == expected


def test_middle_singular_value_matches_svd():
    H = rng.normal(size=(300, 3, 3))
    H[:5] = np.eye(3)  # the reference pose: all three singular values equal
    s = np.linalg.svd(H, compute_uv=False)[:, 1]
    np.testing.assert_allclose([camera.middle_singular_value(h) for h in H], s, rtol=1e-9)


def test_pattern_has_grid_and_nested_square():
    pts = pattern_points(3, 0.8, 0.12)
    assert pts.shape == (13, 2)
    assert np.abs(pts).max() == pytest.approx(0.4)
    assert len(pattern_points(3, 0.8, 0.0)) == 9


def test_outer_grid_leaves_the_view_low_down():
    c = constants(pattern={"nested_side_m": 0.0})
    x = np.zeros(12)
    x[2] = c["platform"][2] - 0.45  # 0.45 m above: only the middle row stays in view
    _, seen, n_vis, _ = measure(c, x, 0.0)
    assert not seen and n_vis == 3


def test_with_30_percent_of_the_pattern_hidden_the_error_stays_within_1_cm_at_1_m():
    """A fixed occlusion hides 30% of the points (which, drawn per case): from 1 m above the
    platform, with 0.5 px of noise, the error from the points left is within 1 cm of the
    error from all of them, frame by frame."""
    from dockctl.sim.navigation import Noise

    c = pack([Scenario(camera={"pixel_noise_px": 0.5, "occlusion": {"fixed_fraction": 0.3}})])[0]
    worst = 0.0
    for seed in range(50):
        occluded = Noise(c, seed).occluded()
        assert occluded.sum() == round(0.3 * c["n_points"])
        x = random_state(c, (1.0, 1.0))
        x[3:5] *= 0.2  # a docking attitude
        noise = 0.5 * rng.standard_normal((PMAX, 2))
        e_all, seen_all, n_all, _ = measure(c, x, 0.0, noise)
        e_part, seen_part, n_part, _ = measure(c, x, 0.0, noise, occluded.astype(np.uint8))
        assert seen_all and seen_part and n_part < n_all
        worst = max(worst, float(np.abs(e_part - e_all).max()))
    assert worst < 0.01


def test_a_lost_frame_sees_nothing_and_points_hide_at_their_rate():
    """frame_loss: a draw below it loses the frame; occlusion.per_frame: each point hidden when
    its draw is below it, about that share of the points over many frames."""
    from dockctl.sim.core.layout import FRAME_FAIL, N_DRAWS

    c = pack([Scenario(camera={"frame_loss": 0.1, "occlusion": {"per_frame": 0.2}})])[0]
    x = np.zeros(12)
    x[2] = c["platform"][2] - 2.0
    s, sig = np.zeros(1, STATE)[0], np.zeros(1, SIGNALS)[0]
    reference_image(c, s)
    s["x"] = x
    rot_zyx(*x[3:6], sig["R_true"])
    u = np.ones(N_DRAWS)
    u[FRAME_FAIL] = 0.05
    assert not camera.frame(c, s, sig, np.zeros((0, 2)), u, False, NO_CAMERA) and sig["n_vis"] == 0
    seen = []
    for _ in range(400):
        u = rng.random(N_DRAWS)
        u[FRAME_FAIL] = 0.5
        camera.frame(c, s, sig, np.zeros((0, 2)), u, False, NO_CAMERA)
        seen.append(sig["n_vis"])
    share = np.mean(seen) / c["n_points"]
    assert 0.77 < share < 0.83
