"""The study's statistics (talon.studies.statistics) against closed forms and known answers.

Rank correlations: the partial ρ against the closed form of the sample's own Spearman ρs (an
identity) and of a Gaussian population's (Spearman's ρ of a Gaussian pair with correlation r is
(6/π) asin(r/2)); the bootstrap intervals' coverage of the population value over repeated seeded
samples. Survival: the Kaplan–Meier curve against the product-limit estimate by hand, its median
against ln 2 / λ of exponential lifetimes under independent censoring, the log-rank test's size
and power at equal and doubled rates.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import spearmanr

from talon.errors import ConfigError
from talon.studies.statistics import (
    design_matrix,
    kaplan_meier,
    least_event,
    log_rank,
    one_at_a_time,
    partial_rank_correlation,
    per_grasp,
    rank_correlation,
    rank_correlations,
    ranking,
    rho_difference,
    sensitivity,
    survival_by_tercile,
    terciles,
)

IDENTITY_ATOL = 1e-12
"""Rounding between two exact expressions of one statistic [-]."""
NOMINAL = 0.95
"""Nominal coverage of the intervals tested (the library's default level) [-]."""
REPEATS = 200
"""Seeded samples in a coverage or rejection-rate check [-]."""
RATE_SLACK = 3.0 * math.sqrt(NOMINAL * (1.0 - NOMINAL) / REPEATS)
"""Three binomial standard deviations of a rate over REPEATS samples at the nominal level [-]."""
RESAMPLES = 999
"""Bootstrap resamples in the tests (the library's default is 9999) [-]."""
LARGE_N = 20000
"""Units of the large-sample checks against a population value [-]."""
SAMPLING_SDS = 4.0
"""Standard errors ``~1/sqrt(n)`` a large-sample estimate may lie from the population value [-]."""


def spearman_of_gaussian(r: float) -> float:
    """Spearman's ρ of a bivariate Gaussian pair with Pearson correlation ``r`` (Pearson, 1907)."""
    return 6.0 / math.pi * math.asin(r / 2.0)


def partial_formula(r_xy: float, r_xz: float, r_yz: float) -> float:
    """The first-order partial correlation of x and y given z, from the three correlations."""
    return (r_xy - r_xz * r_yz) / math.sqrt((1.0 - r_xz**2) * (1.0 - r_yz**2))


CORR = np.array([[1.0, 0.6, 0.5], [0.6, 1.0, 0.4], [0.5, 0.4, 1.0]])
"""Correlation matrix of (x, y, z) in the trivariate Gaussian cases."""


def gaussian(n: int, seed: int, corr: np.ndarray = CORR) -> np.ndarray:
    return np.random.default_rng(seed).multivariate_normal(np.zeros(len(corr)), corr, size=n).T


# ---------------------------------------------------------------------- rank correlations
def test_rank_correlation_is_spearmans_rho_of_scipy():
    """The statistic is scipy's Spearman ρ, ties (a censored target at its cap) included."""
    x, y, _ = gaussian(50, 1)
    y = np.minimum(y, np.quantile(y, 0.8))  # a fifth of the units tie at the 'cap'
    est = rank_correlation(x, y, n_resamples=RESAMPLES)
    assert est.statistic == pytest.approx(spearmanr(x, y).statistic, abs=IDENTITY_ATOL)
    assert est.low < est.statistic < est.high
    assert est.units == 50 and est.resamples == RESAMPLES


def test_undefined_units_are_left_out():
    """A unit with None or NaN in either variable is not in the statistic."""
    x, y, _ = gaussian(30, 2)
    xs = [None, math.nan, *x[2:]]
    est = rank_correlation(xs, y, n_resamples=RESAMPLES)
    assert est.units == 28
    assert est.statistic == pytest.approx(spearmanr(x[2:], y[2:]).statistic, abs=IDENTITY_ATOL)


def test_partial_rank_correlation_is_the_closed_form_of_the_sample_rank_correlations():
    """With one numeric covariate, the correlation of the rank residuals equals
    (ρ_xy − ρ_xz ρ_yz) / sqrt((1 − ρ_xz²)(1 − ρ_yz²)) of the sample's Spearman ρs (scipy's)."""
    x, y, z = gaussian(80, 3)
    r = spearmanr(np.column_stack([x, y, z])).statistic
    est = partial_rank_correlation(x, y, {"z": z}, n_resamples=RESAMPLES)
    assert est.statistic == pytest.approx(partial_formula(r[0, 1], r[0, 2], r[1, 2]), abs=IDENTITY_ATOL)
    assert est.low < est.statistic < est.high


def test_partial_rank_correlation_of_a_large_gaussian_sample_is_the_population_value():
    """On a large trivariate Gaussian sample the partial ρ is the closed form of the population's
    Spearman ρs, (6/π) asin(r/2) of each pair."""
    x, y, z = gaussian(LARGE_N, 4)
    rs = {k: spearman_of_gaussian(CORR[i, j]) for k, (i, j) in {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}.items()}
    truth = partial_formula(rs["xy"], rs["xz"], rs["yz"])
    est = partial_rank_correlation(x, y, {"z": z}, n_resamples=20, method="percentile")
    assert est.statistic == pytest.approx(truth, abs=SAMPLING_SDS / math.sqrt(LARGE_N))
    # the plain rank correlation is the population's too, and well above the partial one
    assert rank_correlation(x, y, n_resamples=20, method="percentile").statistic == pytest.approx(
        rs["xy"], abs=SAMPLING_SDS / math.sqrt(LARGE_N)
    )


def test_a_categorical_covariate_explains_away_a_shared_group_effect():
    """x and y share only a group effect (hand, object): their ρ is large, their partial ρ given
    the group is about 0 and equals, exactly, the correlation of the ranks centred in each group."""
    rng = np.random.default_rng(5)
    groups = rng.choice(["box", "cylinder", "sphere"], size=300)
    effect = np.array([{"box": 0.0, "cylinder": 2.0, "sphere": 4.0}[g] for g in groups])
    x, y = effect + rng.normal(size=300), effect + rng.normal(size=300)
    assert rank_correlation(x, y, n_resamples=RESAMPLES).statistic > 0.5
    est = partial_rank_correlation(x, y, {"object": list(groups)}, n_resamples=RESAMPLES)
    rx, ry = spearman_ranks(x), spearman_ranks(y)
    for g in set(groups):  # brute force: residuals on one-hot columns are ranks less their group mean
        rx[groups == g] -= rx[groups == g].mean()
        ry[groups == g] -= ry[groups == g].mean()
    assert est.statistic == pytest.approx(np.corrcoef(rx, ry)[0, 1], abs=IDENTITY_ATOL)
    assert abs(est.statistic) < SAMPLING_SDS / math.sqrt(300)
    assert not est.excludes(0.0)


def spearman_ranks(v: np.ndarray) -> np.ndarray:
    from scipy.stats import rankdata

    return rankdata(v).astype(float)


def test_design_matrix_ranks_numbers_and_one_hot_encodes_labels():
    """A constant, the ranks of a number, one column per level but the first of a label."""
    d = design_matrix({"mu": [0.5, 1.0, 0.78, 0.5], "hand": ["a", "b", "c", "b"]}, np.arange(4))
    expected = [[1, 1.5, 0, 0], [1, 4, 1, 0], [1, 3, 0, 1], [1, 1.5, 1, 0]]
    np.testing.assert_array_equal(d, expected)


def test_bootstrap_intervals_cover_the_population_value_at_about_the_nominal_rate():
    """Over seeded samples of 40 Gaussian 'grasps', the 95 % intervals of ρ(a, y) and of
    ρ(a, y) − ρ(b, y) hold the population values at 95 % (within three binomial SDs)."""
    corr = np.array([[1.0, 0.8, 0.4], [0.8, 1.0, 0.3], [0.4, 0.3, 1.0]])  # y, a, b
    rho_a, rho_b = spearman_of_gaussian(0.8), spearman_of_gaussian(0.4)
    hits = hits_diff = 0
    for k in range(REPEATS):
        y, a, b = gaussian(40, 1000 + k, corr)
        est = rank_correlation(a, y, n_resamples=RESAMPLES, seed=k)
        hits += est.low <= rho_a <= est.high
        diff = rho_difference(a, b, y, n_resamples=RESAMPLES, seed=k)
        hits_diff += diff.low <= rho_a - rho_b <= diff.high
    assert abs(hits / REPEATS - NOMINAL) <= RATE_SLACK
    assert abs(hits_diff / REPEATS - NOMINAL) <= RATE_SLACK


def test_rho_difference_of_a_measure_and_its_monotone_transform_is_zero():
    """ρ is a rank statistic: a measure and any increasing function of it predict alike, in
    every resample; a predictive measure against noise has an interval above 0."""
    y, a, _ = gaussian(40, 6, np.array([[1.0, 0.9, 0.0], [0.9, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    same = rho_difference(a, np.exp(3 * a), y, n_resamples=RESAMPLES)
    assert (same.statistic, same.low, same.high) == (0.0, 0.0, 0.0)
    noise = np.random.default_rng(7).normal(size=40)
    better = rho_difference(a, noise, y, n_resamples=RESAMPLES)
    assert better.low > 0 and better.excludes(0.0)


def test_resamples_that_leave_rho_undefined_are_counted_and_left_out():
    """x is constant but for one unit: a resample without that unit (probability (1 − 1/n)^n) has
    no ρ. They are counted, about as often as that probability says, and the interval is the
    percentile interval of the others."""
    n = 10
    x = np.zeros(n)
    x[3] = 1.0
    y = np.random.default_rng(18).normal(size=n)
    est = rank_correlation(x, y, n_resamples=RESAMPLES)
    p_missing = (1 - 1 / n) ** n
    expected, sd = RESAMPLES * p_missing, math.sqrt(RESAMPLES * p_missing * (1 - p_missing))
    assert abs(est.undefined_resamples - expected) <= SAMPLING_SDS * sd
    assert est.method == "percentile" and -1.0 <= est.low <= est.high <= 1.0


def test_the_resampling_is_seeded():
    """The same seed gives the same interval; another seed another one."""
    x, y, _ = gaussian(30, 8)
    one, two = (rank_correlation(x, y, n_resamples=RESAMPLES, seed=s) for s in (1, 1))
    assert one == two
    assert rank_correlation(x, y, n_resamples=RESAMPLES, seed=2) != one


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: rank_correlation([1, 2, 3, 4], [1, 2, 3]), "y"),
        (lambda: rank_correlation([1, 2, 3, 4, 5], [1, 2, 3, 4, 5], confidence=95), "confidence"),
        (lambda: rank_correlation([1, 2, 3, 4, 5], [1, 2, 3, 4, 5], method="bca"), "method"),
        (lambda: rank_correlation([1, 2, None, 4, 5], [1, 2, 3, None, 5]), "x, y"),
        (lambda: partial_rank_correlation([1, 2, 3, 4], [1, 2, 3, 4], {}), "covariates"),
        (lambda: kaplan_meier([1.0, -2.0], [True, True]), "time"),
        (lambda: survival_by_tercile([1, 1, 1, 1], [1, 2, 3, 4], [True] * 4, name="PCR"), "PCR"),
    ],
)
def test_bad_input_is_one_config_error_naming_it(call, field):
    """A wrong length, level, method, too few units, no covariate, a negative magnitude or a
    measure that cannot be split in terciles: a ConfigError naming what was wrong."""
    with pytest.raises(ConfigError) as err:
        call()
    assert err.value.field == field


# ---------------------------------------------------------------------- survival
def test_kaplan_meier_is_the_product_limit_estimate_by_hand():
    """Events at 1, 3, 4 and censorings at 2, 5: S = 4/5, then 4/5 · 2/3, then · 1/2; median 4."""
    km = kaplan_meier([3.0, 1.0, 2.0, 5.0, 4.0], [True, True, False, False, True])
    np.testing.assert_allclose(km.at([0.5, 1.0, 2.5, 3.0, 4.0, 9.0]), [1, 0.8, 0.8, 0.8 * 2 / 3, 0.8 / 3, 0.8 / 3])
    assert (km.units, km.events, km.censored, km.median) == (5, 3, 2, 4.0)


def test_kaplan_meier_without_censoring_is_the_empirical_survival():
    """No censoring: S(s) is the fraction of units beyond s."""
    t = np.random.default_rng(9).exponential(size=50)
    km = kaplan_meier(t, np.ones(50, bool))
    grid = np.linspace(0, 3, 31)
    np.testing.assert_allclose(km.at(grid), [(t > s).mean() for s in grid], atol=IDENTITY_ATOL)


def test_kaplan_meier_median_of_censored_exponential_lifetimes_is_ln2_over_lambda():
    """Exponential lifetimes (rate λ) under independent exponential censoring: the median's
    interval holds ln 2 / λ in about 95 % of seeded samples, and the estimate is near it."""
    lam = 0.5
    truth = math.log(2) / lam
    hits, medians = 0, []
    for k in range(REPEATS):
        rng = np.random.default_rng([11, k])
        life, cens = rng.exponential(1 / lam, 200), rng.exponential(2 / lam, 200)
        km = kaplan_meier(np.minimum(life, cens), life <= cens)
        hits += km.median_low <= truth <= km.median_high
        medians.append(km.median)
    assert abs(hits / REPEATS - NOMINAL) <= RATE_SLACK
    assert np.median(medians) == pytest.approx(truth, rel=0.05)


def _exp_sample(rng: np.random.Generator, lam: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    life, cens = rng.exponential(1 / lam, n), rng.exponential(2 / lam, n)
    return np.minimum(life, cens), life <= cens


def test_log_rank_rejects_different_rates_and_holds_its_size_at_equal_rates():
    """Rates λ and 2λ (100 units each, censored): rejected at 5 % in nearly every seeded sample,
    the faster group's statistic positive (more losses than expected); equal rates: rejected at
    about 5 %."""
    lam, n = 0.5, 100
    false_alarms = misses = 0
    for k in range(REPEATS):
        rng = np.random.default_rng([12, k])
        a, same, fast = _exp_sample(rng, lam, n), _exp_sample(rng, lam, n), _exp_sample(rng, 2 * lam, n)
        false_alarms += log_rank(a, same, ("a", "b")).pvalue < 1 - NOMINAL
        test = log_rank(fast, a, ("fast", "a"))
        misses += not (test.pvalue < 1 - NOMINAL and test.statistic > 0)
    assert false_alarms / REPEATS <= (1 - NOMINAL) + RATE_SLACK
    assert misses / REPEATS <= RATE_SLACK


def test_survival_by_tercile_orders_the_curves_when_the_measure_predicts_the_loss():
    """Loss rate falling with the measure: the high tercile holds longest and the test rejects;
    for a measure unrelated to the loss it rejects in at most about 5 % of seeded samples."""
    rng = np.random.default_rng(13)
    m = rng.uniform(size=240)
    life = rng.exponential(np.exp(3.0 * (m - 0.5)))  # mean life e^-1.5 .. e^1.5
    cap = 5.0
    res = survival_by_tercile(m, np.minimum(life, cap), life <= cap, name="PGR")
    low, mid, high = res.curves
    assert low.median < mid.median < high.median
    assert res.pvalue < 1e-3
    assert [c.label for c in res.curves] == ["PGR low", "PGR middle", "PGR high"]
    assert res.ranges[0][1] < res.ranges[1][0] and res.ranges[1][1] < res.ranges[2][0]
    # A measure unrelated to the loss: the global (Bonferroni) test rejects at most at its level.
    false_alarms = 0
    for k in range(REPEATS):
        rng = np.random.default_rng([14, k])
        life = rng.exponential(size=90)
        null = survival_by_tercile(rng.uniform(size=90), np.minimum(life, cap), life <= cap)
        false_alarms += null.pvalue < 1 - NOMINAL
    assert false_alarms / REPEATS <= (1 - NOMINAL) + RATE_SLACK


def test_terciles_are_near_equal_and_keep_ties_together():
    """Ten distinct values: groups of 4, 3, 3 by rank; tied values share a tercile."""
    assert terciles(np.arange(10.0)[::-1]).tolist() == [2, 2, 2, 1, 1, 1, 0, 0, 0, 0]
    g = terciles([1, 2, 2, 2, 3, 4])
    assert len(set(g[1:4])) == 1


def test_least_event_is_the_least_loss_over_directions_as_one_censored_value():
    """The least observed loss when no censoring comes before it, else censored at the first cap."""
    assert least_event([7.0, 3.0, 30.0], [True, True, False]) == (3.0, True)
    assert least_event([30.0, 30.0], [False, False]) == (30.0, False)
    assert least_event([5.0, 2.0, 9.0], [True, False, True]) == (2.0, False)


# ---------------------------------------------------------------------- sensitivity
def test_sensitivity_recomputes_the_conclusion_under_each_alternative_setting():
    """A table built per setting, one setting changed at a time: the conclusion ('the best
    predictor') holds where the target still follows measure A and is reported as not holding
    where the setting makes it follow B; every table was built from the whole setting."""
    rng = np.random.default_rng(15)
    strength, other = rng.normal(size=40), rng.normal(size=40)
    measures = {"A": strength + 0.3 * rng.normal(size=40), "B": other + 0.3 * rng.normal(size=40)}
    built = []

    def table_of(setting):
        built.append(dict(setting))
        driver = strength if setting["length"] < 0.1 else other  # a long L: moments dominate, B's business
        return np.exp(driver) * setting["loss_distance"] / 2e-3

    def conclude(target):
        return ranking(rank_correlations(measures, target, n_resamples=RESAMPLES))[0]

    baseline = {"loss_distance": 2e-3, "length": 0.05}
    alternatives = one_at_a_time(baseline, {"loss_distance": [1e-3, 2e-3, 4e-3], "length": [0.2]})
    assert list(alternatives) == ["loss_distance=0.001", "loss_distance=0.004", "length=0.2"]
    report = sensitivity(table_of, conclude, baseline, alternatives)
    assert report.conclusion == "A"
    assert [a.conclusion for a in report.alternatives] == ["A", "A", "B"]
    assert not report.robust and report.disagreeing == ("length=0.2",)
    assert built == [baseline, *alternatives.values()]
    with pytest.raises(ConfigError):
        one_at_a_time(baseline, {"cone_rtol": [1e-2]})


# ---------------------------------------------------------------------- figures
def test_figures_are_written_headless_with_one_panel_per_measure(tmp_path):
    """Each figure is a PNG drawn without a display; the grid figures have one panel per measure,
    three to a row (so four measures make 3 x 2 panels)."""
    from matplotlib.image import imread

    from talon.studies.statistics.figures import (
        DPI,
        PANEL_SIZE,
        plot_loss_against_measures,
        plot_partial_correlations,
        plot_rank_correlations,
        plot_survival,
    )

    rng = np.random.default_rng(16)
    m = {k: rng.uniform(size=30) for k in ("CR", "PCR", "PGR", "squeeze × μ")}
    life = rng.exponential(np.exp(m["PGR"]))
    t, e = np.minimum(life, 2.0), life <= 2.0
    rho = rank_correlations(m, t, n_resamples=RESAMPLES)
    part = {k: partial_rank_correlation(v, t, {"squeeze × μ": m["squeeze × μ"]}, n_resamples=RESAMPLES)
            for k, v in m.items() if k != "squeeze × μ"}  # fmt: skip
    paths = [
        plot_rank_correlations({"least s_loss": rho}, tmp_path / "rho.png"),
        plot_partial_correlations({"least s_loss": part}, tmp_path / "partial.png"),
        plot_survival([survival_by_tercile(v, t, e, name=k) for k, v in m.items()], tmp_path / "km.png"),
        plot_loss_against_measures(m, t, e, tmp_path / "scatter.png", rho=rho),
    ]
    grid = (round(2 * PANEL_SIZE[1] * DPI), round(3 * PANEL_SIZE[0] * DPI))  # rows x columns of pixels
    for p in paths:
        image = imread(p)
        assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100
    assert imread(paths[2]).shape[:2] == grid
    assert imread(paths[3]).shape[:2] == grid


# ---------------------------------------------------------------------- a study's units and its statistics
STUDY_CAP = 400.0
"""Cap of the synthetic study's ramps [scaled units] (its firmest grasps reach it)."""


def _study_rows(grasps: int = 24, directions: int = 5, cap: float = STUDY_CAP, seed: int = 17) -> list[dict]:
    """Rows of a synthetic study: a grasp's loss rate falls with its squeeze; measure 'pgr' follows it."""
    rng = np.random.default_rng(seed)
    rows = []
    for g in range(grasps):
        squeeze, mu = rng.uniform(1, 5), rng.uniform(0.5, 1.0)
        pgr = squeeze + rng.normal()
        for d in range(directions):
            life = np.exp(1.5 * squeeze) * rng.uniform(0.5, 1.5)
            rows.append({"grasp": f"g{g}", "direction": d, "squeeze_deg": squeeze, "friction": mu,
                         "object": ("box", "sphere")[g % 2], "pgr": pgr, "s_loss": life if life <= cap else None,
                         "s_end": min(life, cap)})  # fmt: skip
    return rows


def test_per_grasp_reduces_each_grasps_directions_to_one_unit():
    """One unit per grasp: its columns, its least loss (censored only if a cap comes first) and
    its mean with censored ramps at the cap, as computed by hand from its rows."""
    rows = _study_rows()
    units = per_grasp(rows, ["pgr", "squeeze_deg", "object"])
    assert len(units.grasps) == 24 and units.ramps == len(rows)
    assert units.censored_ramps == sum(r["s_loss"] is None for r in rows)
    for k, g in enumerate(units.grasps):
        rs = [r for r in rows if r["grasp"] == g]
        seen = [r["s_loss"] for r in rs if r["s_loss"] is not None]
        assert units.least[k] == (min(seen) if seen else STUDY_CAP)
        assert bool(units.least_observed[k]) == bool(seen)
        assert units.mean_capped[k] == pytest.approx(np.mean([r["s_end"] for r in rs]))
        assert units["object"][k] == rs[0]["object"] and units["pgr"][k] == rs[0]["pgr"]
    rows[1] = {**rows[1], "pgr": rows[1]["pgr"] + 1.0}  # not one value per grasp any more
    with pytest.raises(ConfigError) as err:
        per_grasp(rows, ["pgr"])
    assert err.value.field == "pgr of grasp 'g0'"
    with pytest.raises(ConfigError):
        per_grasp(rows, ["hand"])


def test_analyse_gives_each_predictors_rho_partial_rho_difference_and_tercile_curves(tmp_path):
    """Every estimate of the study in one call: ρ is scipy's Spearman ρ of the predictor and the
    target, the difference is that of two ρs, one tercile analysis per predictor; the figures are
    written."""
    from talon.studies.statistics import FIGURES, TARGETS, analyse, write_figures

    units = per_grasp(_study_rows(), ["pgr", "squeeze_deg", "friction", "object"])
    predictors = {"pgr": units["pgr"], "squeeze": units["squeeze_deg"], "mu": units["friction"]}
    stats = analyse(units, predictors, {"squeeze": units["squeeze_deg"], "object": units["object"]},
                    reference="mu", n_resamples=RESAMPLES)  # fmt: skip
    for target, y in zip(TARGETS, (units.least, units.mean_capped), strict=True):
        for m, x in predictors.items():
            assert stats.rho[target][m].statistic == pytest.approx(spearmanr(x, y).statistic, abs=IDENTITY_ATOL)
        diff = stats.versus[target]["pgr"].statistic
        assert diff == pytest.approx(stats.rho[target]["pgr"].statistic - stats.rho[target]["mu"].statistic)
        assert set(stats.partial[target]) == set(predictors) and "mu" not in stats.versus[target]
    assert [s.measure for s in stats.survival] == list(predictors)
    assert stats.rho["least s_loss"]["squeeze"].low > 0  # the loss follows the squeeze by construction
    assert stats.censored_fraction == units.censored_ramps / units.ramps
    assert [p.name for p in write_figures(stats, units, predictors, tmp_path)] == list(FIGURES)
    with pytest.raises(ConfigError):
        analyse(units, predictors, {"squeeze": units["squeeze_deg"]}, reference="cr")
