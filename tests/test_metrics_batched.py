"""The batched measures equal the per-map functions, map by map (to 1e-12 relative)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli.metrics import (
    MetricInputError,
    baron_correlation,
    derivative_noise,
    derivative_noise_known,
    map_agreement,
    map_score,
    mean_entropy,
    occupied_agreement,
    occupied_f1,
)
from sonargrid_cli.metrics import batched
from sonargrid_cli.metrics.vsdns import (
    cell_moments,
    literal_sigma_from_moments,
    literal_vsdns_from_moments,
    vsdns_from_moments,
)
from sonargrid_cli.metrics.batched import (
    baron_correlation_many,
    derivative_noise_many,
    map_agreement_many,
    map_score_many,
    mean_entropy_many,
    occupied_agreement_many,
    occupied_f1_many,
)

RTOL = 1e-12


def random_maps(seed: int, k: int, ny: int, nx: int) -> np.ndarray:
    """Maps mixing unknown cells (0.5), certain ones (0, 1) and values in between; some all unknown."""
    rng = np.random.default_rng(seed)
    maps = rng.random((k, ny, nx))
    kind = rng.integers(0, 5, size=maps.shape)
    maps[kind == 0] = 0.5
    maps[kind == 1] = rng.choice([0.0, 1.0], size=int(np.count_nonzero(kind == 1)))
    maps[rng.random(k) < 0.2] = 0.5  # whole maps never updated
    return maps


def random_truth(seed: int, ny: int, nx: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed + 1)
    return rng.random((ny, nx)) < 0.3, rng.random((ny, nx)) < 0.7


def assert_each(batch, reference, maps, *others):
    """``batch[k]`` equals ``reference(maps[k], *others_k)`` for every k (NaN where it is NaN)."""
    expected = np.array([reference(maps[k], *(o[k] for o in others)) for k in range(len(maps))], dtype=float)
    np.testing.assert_allclose(np.asarray(batch, dtype=float), expected, rtol=RTOL, atol=0.0)


shapes = st.tuples(st.integers(0, 2**31), st.integers(1, 7), st.integers(1, 12), st.integers(1, 12))


@settings(max_examples=40, deadline=None)
@given(shapes, st.sampled_from([(3, 3), (1, 3), (5, 3)]))
def test_noise_equals_per_map(shape, window):
    seed, k, ny, nx = shape
    maps = random_maps(seed, k, ny, nx)
    got = derivative_noise_many(maps, window)
    assert_each(got.total, lambda m: derivative_noise(m, window)[0], maps)
    assert_each(got.mean, lambda m: derivative_noise(m, window)[1], maps)
    assert_each(got.known, lambda m: derivative_noise_known(m, window), maps)


@settings(max_examples=40, deadline=None)
@given(shapes, st.sampled_from([0.5, 0.3, 0.9]))
def test_agreements_equal_per_map(shape, threshold):
    seed, k, ny, nx = shape
    a, b = random_maps(seed, k, ny, nx), random_maps(seed + 7, k, ny, nx)
    got = map_agreement_many(a, b, threshold)
    for field in ("positive", "negative", "agreement", "only_a", "only_b"):
        assert_each(getattr(got, field), lambda x, y: getattr(map_agreement(x, y, threshold), field), a, b)
    occ = occupied_agreement_many(a, b, threshold)
    for field in ("agreement_all", "agree_occupied", "disagree_occupied"):
        assert_each(getattr(occ, field), lambda x, y: getattr(occupied_agreement(x, y, threshold), field), a, b)


@settings(max_examples=40, deadline=None)
@given(shapes)
def test_entropy_equals_per_map(shape):
    maps = random_maps(*shape)
    assert_each(mean_entropy_many(maps), mean_entropy, maps)


@settings(max_examples=40, deadline=None)
@given(shapes, st.booleans(), st.sampled_from([0, 1, 2]))
def test_truth_scores_equal_per_map(shape, with_mask, tolerance):
    seed, k, ny, nx = shape
    maps = random_maps(seed, k, ny, nx)
    truth, observable = random_truth(seed, ny, nx)
    obs = observable if with_mask else None
    assert_each(map_score_many(maps, truth, obs), lambda m: map_score(m, truth, obs), maps)
    assert_each(baron_correlation_many(maps, truth, obs), lambda m: baron_correlation(m, truth, obs), maps)
    assert_each(occupied_f1_many(maps, truth, 0.5, tolerance, obs),
                lambda m: occupied_f1(m, truth, 0.5, tolerance, observable=obs), maps)


def test_all_unknown_maps_give_nan_where_the_per_map_functions_do():
    maps = np.full((3, 6, 5), 0.5)
    truth, observable = random_truth(3, 6, 5)
    assert np.isnan(mean_entropy_many(maps)).all()
    assert np.isnan(derivative_noise_many(maps).known).all()
    assert (derivative_noise_many(maps).total == 0.0).all()
    agree = map_agreement_many(maps, maps)
    assert np.isnan(agree.agreement).all() and (agree.positive == 0).all()
    assert np.isnan(baron_correlation_many(maps, truth, observable)).all()  # a constant map
    assert (map_score_many(maps, truth, observable) == 0.0).all()  # 1 + log2(0.5) per cell


def test_constant_maps_and_constant_truth_give_nan_baron():
    maps = random_maps(5, 4, 8, 8)
    maps[1] = 0.9
    truth = np.zeros((8, 8), dtype=bool)
    truth[2, 3] = True
    got = baron_correlation_many(maps, truth)
    assert np.isnan(got[1]) and np.isfinite(np.delete(got, 1)).all()
    assert np.isnan(baron_correlation_many(maps, np.zeros((8, 8), dtype=bool))).all()
    one = np.zeros((8, 8), dtype=bool)
    one[0, 0] = True
    assert np.isnan(baron_correlation_many(maps, truth, one)).all()  # fewer than two cells


def test_f1_edge_cases_empty_predictions_and_empty_truth():
    maps = np.stack([np.full((5, 5), 0.2), np.full((5, 5), 0.5), np.full((5, 5), 0.9)])
    truth = np.zeros((5, 5), dtype=bool)
    truth[2, 2] = True
    # nothing predicted, something true: 0 (hand-computed); all predicted: precision 9/25, recall 1
    np.testing.assert_allclose(occupied_f1_many(maps, truth, 0.5, 1), [0.0, 0.0, 2 * (9 / 25) / (9 / 25 + 1)])
    empty = np.zeros((5, 5), dtype=bool)
    got = occupied_f1_many(maps, empty, 0.5, 1)
    assert np.isnan(got[0]) and np.isnan(got[1]) and got[2] == 0.0  # nothing on either side: NaN


def test_slabs_bound_the_block_and_do_not_change_results(monkeypatch):
    maps = random_maps(11, 9, 10, 10)
    truth, observable = random_truth(11, 10, 10)
    whole = (derivative_noise_many(maps).total, mean_entropy_many(maps),
             baron_correlation_many(maps, truth, observable), occupied_f1_many(maps, truth, observable=observable),
             map_agreement_many(maps, maps[::-1]).agreement)
    monkeypatch.setattr(batched, "BLOCK_CELLS", 250)  # 2 maps per slab
    assert batched._slabs(9, 100) == [slice(0, 2), slice(2, 4), slice(4, 6), slice(6, 8), slice(8, 9)]
    sliced = (derivative_noise_many(maps).total, mean_entropy_many(maps),
              baron_correlation_many(maps, truth, observable), occupied_f1_many(maps, truth, observable=observable),
              map_agreement_many(maps, maps[::-1]).agreement)
    for x, y in zip(whole, sliced):
        np.testing.assert_allclose(x, y, rtol=RTOL, atol=0.0)  # BLAS may group sums by block size


def test_known_hand_values():
    centre = np.zeros((1, 3, 3))
    centre[0, 1, 1] = 1.0
    got = derivative_noise_many(centre)
    assert got.total.tolist() == [1.0] and got.mean.tolist() == [1.0] and got.known.tolist() == [1.0 / 9]
    np.testing.assert_allclose(mean_entropy_many([[[0.5, 0.25]]]), [0.8112781244591328])  # H(1/4)


@pytest.mark.parametrize("maps, word", [
    (np.full((2, 3), 0.5), "3-D"),
    (np.full((1, 2, 2), 1.5), "[0, 1]"),
    (np.full((1, 2, 2), np.nan), "finite"),
])
def test_bad_stacks_are_refused(maps, word):
    with pytest.raises(MetricInputError, match=word.replace("[", r"\[").replace("]", r"\]")):
        mean_entropy_many(maps)


def test_truth_of_another_shape_is_refused():
    with pytest.raises(MetricInputError, match="grid shape"):
        map_score_many(np.full((2, 3, 3), 0.5), np.zeros((3, 4), dtype=bool))


def test_paper_sized_maps_equal_per_map():
    """100 x 100 maps: long sums, where grouping differences would show."""
    maps = random_maps(21, 6, 100, 100)
    truth, observable = random_truth(21, 100, 100)
    assert_each(derivative_noise_many(maps).total, lambda m: derivative_noise(m)[0], maps)
    assert_each(mean_entropy_many(maps), mean_entropy, maps)
    assert_each(map_score_many(maps, truth, observable), lambda m: map_score(m, truth, observable), maps)
    assert_each(baron_correlation_many(maps, truth, observable), lambda m: baron_correlation(m, truth, observable),
                maps)
    assert_each(occupied_f1_many(maps, truth, 0.5, 1, observable),
                lambda m: occupied_f1(m, truth, 0.5, 1, observable=observable), maps)


def random_moments(seed: int, k: int, n_cells: int, n_readings: int):
    """(K, cells) accumulators from real samples (``vsdns.cell_moments``), with cells that got
    nothing, cells whose samples are all equal (sigma 0 by the cancellation rule) and maps
    that got nothing at all."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(k):
        n_samples = int(rng.integers(0, n_readings * n_cells // 2 + 1)) if rng.random() > 0.15 else 0
        cells = rng.integers(0, n_cells, n_samples)
        values = rng.choice([rng.random(n_samples), np.full(n_samples, 0.9), np.round(rng.random(n_samples), 1)])
        values[values == 0.5] = 0.55
        rows.append(cell_moments(values, cells, n_cells=n_cells))
    return tuple(np.stack([r[i] for r in rows]) for i in range(3))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 6), st.integers(1, 40))
def test_vsdns_pair_equals_the_per_map_functions(seed, k, n_cells):
    n_readings = 4
    count, total, total_sq = random_moments(seed, k, n_cells, n_readings)
    n_readings = max(n_readings, int(count.max()))  # a reading gives a cell at most one value
    literal, seen = batched.vsdns_pair_many(count, total, total_sq, n_readings)
    moments = list(zip(count, total, total_sq))
    assert_each(literal, lambda m: literal_vsdns_from_moments(*m, n_readings), moments)
    assert_each(seen, lambda m: vsdns_from_moments(*m), moments)
    np.testing.assert_array_equal(batched.vsdns_many(count, total, total_sq), seen)
    np.testing.assert_array_equal(batched.literal_vsdns_many(count, total, total_sq, n_readings), literal)
    assert np.isnan(batched.vsdns_pair_many(count, total, total_sq, None)[0]).all()


def test_vsdns_pair_hand_values():
    # Map 0, cell 0: samples 0.9 and 0.7 of 2 readings (sigma 0.1414 both ways); cell 1: 0.2 once
    # (seen: one sample, no sigma; literal: entries 0.2 and 0, sigma 0.1414). Map 1: nothing.
    count = np.array([[2, 1], [0, 0]])
    total = np.array([[0.4 + 0.2, -0.3], [0.0, 0.0]])
    total_sq = np.array([[0.16 + 0.04, 0.09], [0.0, 0.0]])
    literal, seen = batched.vsdns_pair_many(count, total, total_sq, 2)
    np.testing.assert_allclose(seen, [np.sqrt(0.02), np.nan])
    np.testing.assert_allclose(literal, [np.sqrt(0.02), np.nan])


@pytest.mark.parametrize("count, total, total_sq, n_readings, message", [
    ([[2.0]], [[1.0]], [[0.1]], 2, "inconsistent moments"),  # total**2 / count > total_sq
    ([[-1.0]], [[0.0]], [[0.0]], 2, "non-negative integers"),
    ([[1.5]], [[0.1]], [[0.01]], 2, "non-negative integers"),
    ([[1.0]], [[0.1]], [[-0.01]], 2, "total_sq must be non-negative"),
    ([[0.0]], [[0.1]], [[0.01]], 2, "count 0"),
    ([[np.nan]], [[0.1]], [[0.01]], 2, "finite"),
    ([[3.0]], [[0.3]], [[0.03]], 2, "below the largest count"),
    ([[1.0, 1.0]], [[0.1]], [[0.01]], 2, "same shape"),
])
def test_vsdns_pair_refuses_what_the_per_map_functions_refuse(count, total, total_sq, n_readings, message):
    with pytest.raises(MetricInputError, match=message):
        batched.vsdns_pair_many(np.array(count), np.array(total), np.array(total_sq), n_readings)


def test_empty_stacks_give_empty_results():
    empty = np.zeros((0, 4, 4))
    truth = np.zeros((4, 4), dtype=bool)
    assert derivative_noise_many(empty).total.shape == (0,)
    assert mean_entropy_many(empty).shape == (0,) and map_score_many(empty, truth).shape == (0,)
    assert map_agreement_many(empty, empty).agreement.shape == (0,)
    assert occupied_agreement_many(empty, empty).agreement_all.shape == (0,)
    literal, seen = batched.vsdns_pair_many(np.zeros((0, 16)), np.zeros((0, 16)), np.zeros((0, 16)), 3)
    assert literal.shape == seen.shape == (0,)


def test_vsdns_of_one_map_per_leading_index_whatever_its_shape():
    count, total, total_sq = random_moments(5, 3, 12, 4)
    grids = [a.reshape(3, 3, 4) for a in (count, total, total_sq)]
    np.testing.assert_array_equal(batched.vsdns_many(*grids), batched.vsdns_many(count, total, total_sq))
    np.testing.assert_array_equal(batched.literal_vsdns_many(*grids, 40), batched.literal_vsdns_many(count, total, total_sq, 40))


def _refusal(call):
    try:
        call()
    except Exception as exc:  # noqa: BLE001 - the refusal itself is what is compared
        return type(exc), str(exc)
    return None


@pytest.mark.parametrize("count, total, total_sq, n_readings", [
    ([[2.0]], [[1.0]], [[0.1]], 2.5),  # inconsistent moments and a fractional N: N is checked first
    ([[-1.0]], [[0.0]], [[0.0]], None),  # a bad count and no N
    ([[1.0]], [[0.1]], [[0.01]], None),  # good moments, no N
    ([[3.0]], [[0.3]], [[0.03]], 2),  # N below the largest count
    ([[1.0, 1.0]], [0.1, 0.1], [[0.01, 0.01]], 2),  # shapes differ
    ([[1.0]], [[np.inf]], [[0.01]], 2),
])
def test_literal_vsdns_refuses_as_the_per_map_function_in_its_order(count, total, total_sq, n_readings):
    args = [np.array(a) for a in (count, total, total_sq)]
    per_map = _refusal(lambda: literal_sigma_from_moments(*args, n_readings))
    assert per_map is not None
    assert _refusal(lambda: batched.literal_vsdns_many(*args, n_readings)) == per_map
