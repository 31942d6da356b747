import textwrap
from pathlib import Path

import numpy as np
import pytest

from dockctl import campaign
from dockctl.errors import ScenarioError
from dockctl.report.metrics import wilson_interval

ROOT = Path(__file__).resolve().parent.parent


def write(tmp_path, text, name="c.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def problems(tmp_path, text):
    with pytest.raises(ScenarioError) as exc:
        campaign.load(write(tmp_path, text))
    return exc.value.problems


FIVE_MISTAKES = """\
name: five
base:
  current:
    speed: fast
    direction_deg: 500
  dt: 0.01
  platfrom: {depth_m: 10}
sweep:
  current.sped: [0.1, 0.2]
monte_carlo:
  cases: 10
  params:
    start.x: {dist: uniform, low: 2, high: 1}
"""


def test_five_mistakes_give_five_located_lines(tmp_path):
    p = problems(tmp_path, FIVE_MISTAKES)
    f = str(tmp_path / "c.yaml")
    assert p == [
        f"{f}:4:12: base.current.speed: Input should be a valid number",
        f"{f}:5:20: base.current.direction_deg: Input should be less than or equal to 360",
        f"{f}:7:3: base.platfrom: unknown key 'platfrom' (did you mean 'platform'?)",
        f"{f}:9:3: sweep.current.sped: unknown scenario field (did you mean 'current.speed'?)",
        f"{f}:13:14: monte_carlo.params.start.x: Value error, low (2.0) must be below high (1.0)",
    ]


def test_each_mistake_kind(tmp_path):
    f = str(tmp_path / "c.yaml")
    assert problems(tmp_path, "name: a\nbase: {current: {speed: fast}}\n") == [
        f"{f}:2:25: base.current.speed: Input should be a valid number"
    ]
    assert problems(tmp_path, "name: a\nbase: {current: {speed: -1}}\n") == [
        f"{f}:2:25: base.current.speed: Input should be greater than or equal to 0"
    ]
    assert problems(tmp_path, "name: a\nbase:\n  curent: {speed: 1}\n") == [
        f"{f}:3:3: base.curent: unknown key 'curent' (did you mean 'current'?)"
    ]
    assert problems(tmp_path, "name: a\nsweep:\n  current.sped: [1]\n") == [
        f"{f}:3:3: sweep.current.sped: unknown scenario field (did you mean 'current.speed'?)"
    ]
    assert problems(
        tmp_path,
        "name: a\nmonte_carlo:\n  cases: 2\n  params:\n    current.speed: {dist: gauss, mean: 1}\n",
    ) == [
        f"{f}:5:20: monte_carlo.params.current.speed: Input tag 'gauss' found using 'dist' does "
        "not match any of the expected tags: 'uniform', 'normal', 'truncnormal', 'choice'"
    ]


def test_sweep_values_are_checked_at_their_own_line(tmp_path):
    f = str(tmp_path / "c.yaml")
    text = "name: a\nsweep:\n  current.speed:\n    - 0.1\n    - -0.2\n"
    assert problems(tmp_path, text) == [
        f"{f}:5:7: sweep.current.speed[1]: Input should be greater than or equal to 0"
    ]


def test_a_distribution_needs_a_numeric_field_and_a_range_inside_it(tmp_path):
    text = (
        "name: a\nmonte_carlo:\n  cases: 2\n  params:\n"
        "    steps: {dist: uniform, low: 0, high: 1}\n"
        "    current.speed: {dist: uniform, low: 0, high: 9}\n"
    )
    p = problems(tmp_path, text)
    assert p[0].endswith("monte_carlo.params.steps: uniform needs a numeric field; use choice")
    assert p[1].endswith(
        "monte_carlo.params.current.speed: high 9.0 is outside the field's range (<= 3.0)"
    )


def test_too_many_cases_is_refused_before_expansion(tmp_path):
    text = "name: a\nmax_cases: 10\nsweep:\n  current.speed: [0, 0.1, 0.2, 0.3]\n  start.x: [-1, -2, -3]\n"
    [p] = problems(tmp_path, text)
    assert p.endswith("sweep: 12 cases is more than max_cases (10)")


def test_grid_times_draws_ids_seeds_and_params(tmp_path):
    text = """\
    name: g
    seed: 5
    sweep:
      current.speed: [0.0, 0.25]
      steps: [docking]
    monte_carlo:
      cases: 3
      sampler: sobol
      params:
        start.x: {dist: uniform, low: -1, high: 1}
        camera.pixel_noise_px: {dist: choice, values: [0, 2]}
    """
    loaded = campaign.load(write(tmp_path, text))
    cases = campaign.Cases(loaded.campaign)
    assert len(cases) == 6
    ids = [c.id for c in cases]
    assert ids[0] == "c0000_speed0_stepsdocking" and ids[3] == "c0003_speed0.25_stepsdocking"
    # every grid point gets the same draws
    assert [c.overrides["start.x"] for c in cases][:3] == [c.overrides["start.x"] for c in cases][
        3:
    ]
    ss = np.random.SeedSequence(5).spawn(6)
    assert [c.seed for c in cases] == [int(s.generate_state(1, np.uint64)[0]) for s in ss]
    s = cases.scenario(cases[4])
    assert s.current.speed == 0.25 and s.steps == "docking"
    assert cases.params(cases[4], s)["camera.pixel_noise_px"] in (0.0, 2.0)
    assert all(-1 <= c.overrides["start.x"] <= 1 for c in cases)


@pytest.mark.parametrize("sampler", ["random", "sobol", "lhs"])
def test_samplers_are_reproducible_and_follow_their_distribution(tmp_path, sampler):
    text = f"""\
    name: mc
    monte_carlo:
      cases: 512
      sampler: {sampler}
      params:
        current.speed: {{dist: truncnormal, mean: 0.2, std: 0.1, low: 0.1, high: 0.3}}
        start.y: {{dist: normal, mean: 1.0, std: 0.5}}
        vehicle.mass_error: {{dist: choice, values: [0.0, 0.1], weights: [3, 1]}}
    """
    c = campaign.load(write(tmp_path, text)).campaign
    a, b = campaign.Cases(c), campaign.Cases(c)
    assert all(list(a.draws[p]) == list(b.draws[p]) for p in a.draws)
    speed = np.array(a.draws["current.speed"])
    assert speed.min() >= 0.1 and speed.max() <= 0.3
    y = np.array(a.draws["start.y"])
    assert abs(y.mean() - 1.0) < 0.08 and abs(y.std() - 0.5) < 0.08
    share = np.mean(np.array(a.draws["vehicle.mass_error"]) == 0.1)
    assert abs(share - 0.25) < 0.06


def test_normal_draws_are_clipped_to_the_field_and_reported_as_applied(tmp_path):
    text = """\
    name: clip
    monte_carlo:
      cases: 200
      params:
        current.speed: {dist: normal, mean: 0.0, std: 0.2}
    """
    c = campaign.load(write(tmp_path, text)).campaign
    cases = campaign.Cases(c)
    speeds = [cases.params(k, cases.scenario(k))["current.speed"] for k in cases]
    assert min(speeds) == 0.0 and sum(s == 0.0 for s in speeds) > 50


def test_wilson_interval():
    lo, hi = wilson_interval(18, 18)
    assert lo == pytest.approx(0.8241, abs=1e-4) and hi == 1.0
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(0.4038, abs=1e-4) and hi == pytest.approx(0.5962, abs=1e-4)


@pytest.mark.parametrize(
    "name",
    ["monte_carlo", "at_sea", "rough_sea", "moving_sea", "current_limit", "paper_vs_robust"],
)
def test_a_case_s_scenario_is_the_one_validating_it_whole_gives(name):
    """Cases.scenario copies the sections a case's values set rather than validating the
    whole: the same scenario, field for field and type for type (its JSON)."""
    from dockctl.campaign.paths import set_path
    from dockctl.campaign.scenario import Scenario

    cases = campaign.Cases(campaign.load(ROOT / "scenarios" / f"{name}.yaml").campaign)
    for i in range(0, len(cases), max(1, len(cases) // 40)):
        c = cases[i]
        doc = cases.campaign.base.model_dump()
        for path, value in c.overrides.items():
            doc = set_path(doc, path, value)
        whole = Scenario.model_validate(doc)
        assert cases.scenario(c).model_dump_json() == whole.model_dump_json(), c.id


def test_a_combination_that_breaks_a_rule_of_the_whole_is_refused(tmp_path):
    """Each swept value is valid alone; together 0.05 s of mission at dt 0.1 s is none."""
    text = """\
    name: rule
    sweep:
      time_limit_s: [0.05, 1]
      dt: [0.01, 0.1]
    """
    cases = campaign.Cases(campaign.load(write(tmp_path, text)).campaign)
    assert cases.scenario(cases[0]).dt == 0.01
    with pytest.raises(ValueError, match="shorter than one step of dt = 0.1 s"):
        cases.scenario(cases[1])


def test_the_latin_hypercube_is_scipy_stats_own():
    from scipy.stats import qmc

    from dockctl.campaign.draws import latin_hypercube

    for seed, n, d in [(0, 1, 1), (1, 7, 3), (2, 1000, 4), (3, 513, 12)]:
        ours = latin_hypercube(np.random.default_rng(seed), n, d)
        want = qmc.LatinHypercube(d, rng=np.random.default_rng(seed)).random(n)
        assert ours.tobytes() == want.tobytes(), (seed, n, d)
        strata = np.sort(np.floor(ours * n), axis=0)  # one point in each stratum, each column
        assert (strata == np.arange(n)[:, None]).all()


def test_the_quantile_functions_are_scipy_stats_own_bits():
    from scipy import stats

    from dockctl.campaign.quantiles import norm_ppf, truncnorm_ppf

    rng = np.random.default_rng(3)
    ends = np.array([1e-12, 1e-6, 0.5, 1 - 1e-6, 1 - 1e-12])
    for trial in range(300):
        mean = rng.normal() * 10.0 ** rng.integers(-3, 4)
        std = abs(rng.normal()) * 10.0 ** rng.integers(-3, 3) + 1e-9
        low = mean + 5 * std * rng.normal()
        high = low + 6 * std * abs(rng.normal()) + 1e-9
        if trial % 3:  # far in either tail, where the truncated normal is computed in logs
            side = 1 if trial % 3 == 1 else -1
            low, high = sorted((mean + side * 38 * std, mean + side * 40 * std))
        u = np.concatenate([rng.random(20), ends])
        a, b = (low - mean) / std, (high - mean) / std
        want = stats.truncnorm.ppf(u, a, b, loc=mean, scale=std)
        assert truncnorm_ppf(u, a, b, mean, std).tobytes() == want.tobytes(), (mean, std, a, b)
        want = stats.norm.ppf(u, loc=mean, scale=std)
        assert norm_ppf(u, mean, std).tobytes() == want.tobytes()
    a = b = (1.0 - 1e300) / 1e-300  # beyond floating point: not a distribution
    assert np.isnan(truncnorm_ppf(ends, a, b, 1e300, 1e-300)).all()
