"""Held-out prediction (metrics.heldout) and the rank truth scores (truth_auc, truth_ll): hand-listed
samples, brute-force references, a plain-Python forward model, and properties."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from sonargrid_cli.errors import ParameterError
from sonargrid_cli.metrics import MAP_SCORE_CLIP, map_score, truth_auc, truth_ll
from sonargrid_cli.metrics import batched, heldout, ranking
from sonargrid_cli.metrics.heldout import HeldoutOptions, PredictionSet

NX, NY = 8, 6  # cells of 1 unit: cell (ix, iy) is [ix, ix + 1) x [iy, iy + 1), flat iy * NX + ix
R = 5.0  # max range, cells

# Four readings whose samples can be listed by hand: (cx, cy, heading, s, no_echo)
HAND = [
    (0.5, 2.5, 0.0, 4.0, False),  # along row 2: free x 0.5..3.5, echo at x 4.5
    (2.5, 0.5, math.pi / 2, 3.0, False),  # up column 2: free y 0.5..2.5, echo at y 3.5
    (7.5, 4.5, math.pi, R, True),  # no echo, leftwards along row 4
    (0.5, 0.5, math.atan2(1.0, 2.0), 1.4 * math.sqrt(5.0), False),  # slope 1/2: echo (3.3, 1.9)
]


def cell(ix, iy):
    return iy * NX + ix


HAND_SAMPLES = {  # reading -> (free cells in order along the axis, occupied cell or None)
    "drop": [
        ([cell(0, 2), cell(1, 2), cell(2, 2), cell(3, 2)], cell(4, 2)),
        ([cell(2, 0), cell(2, 1), cell(2, 2)], cell(2, 3)),
        ([], None),
        # from (0.5, 0.5) to (2.405, 1.453): crosses x = 1 at y 0.75, y = 1 at x 1.5, x = 2 at y 1.25
        ([cell(0, 0), cell(1, 0), cell(1, 1), cell(2, 1)], cell(3, 1)),
    ],
}
HAND_SAMPLES["free"] = list(HAND_SAMPLES["drop"])
HAND_SAMPLES["free"][2] = ([cell(ix, 4) for ix in (7, 6, 5, 4, 3, 2)], None)  # x 7.5 down to 2.5


def hand_set(policy="drop", cone=12.5, parts=None):
    cx, cy, th, s, ne = (np.array(v) for v in zip(*HAND))
    part = np.zeros(len(HAND), np.int64) if parts is None else np.asarray(parts)
    return PredictionSet.build(cx, cy, th, s, ne, part, 1 if parts is None else 2, R, NX, NY, policy, cone)


@pytest.mark.parametrize("policy", ["drop", "free"])
def test_axis_samples_are_the_hand_listed_cells(policy):
    pset = hand_set(policy)
    for k, (free, occupied) in enumerate(HAND_SAMPLES[policy]):
        rows = slice(pset.sample_offsets[k], pset.sample_offsets[k + 1])
        cells, occ = list(pset.sample_cell[rows]), list(pset.sample_occupied[rows])
        assert cells == free + ([] if occupied is None else [occupied]), k
        assert occ == [False] * len(free) + ([] if occupied is None else [True]), k


def test_the_echo_cell_is_never_a_free_sample_and_cells_outside_the_grid_are_none():
    # diagonal, s = 1.1: echo at (0.83, 0.83), the free segment [0, 0.1] in the echo's own cell
    o, c, occ = heldout.axis_samples([0.05], [0.05], [math.pi / 4], [1.1], [False], R, NX, NY)
    assert list(c) == [cell(0, 0)] and list(occ) == [True]
    o, c, occ = heldout.axis_samples([0.5], [0.5], [0.0], [1.2], [False], R, NX, NY)  # along x: two cells
    assert list(c) == [cell(0, 0), cell(1, 0)] and list(occ) == [False, True]
    o, c, occ = heldout.axis_samples([0.2], [0.5], [0.0], [0.5], [False], R, NX, NY)
    assert list(c) == [cell(0, 0)] and list(occ) == [True]  # s - 1 < 0: no free sample
    # leaving the grid: the echo is outside (no occupied sample), free cells stop at the border
    o, c, occ = heldout.axis_samples([5.5], [0.5], [0.0], [4.5], [False], R, NX, NY)
    assert list(c) == [cell(5, 0), cell(6, 0), cell(7, 0)] and not occ.any()
    o, c, occ = heldout.axis_samples([-3.0], [0.5], [0.0], [4.5], [False], R, NX, NY)  # starts outside
    assert list(c) == [cell(0, 0), cell(1, 0)] and list(occ) == [False, True]  # free to x 0.5, echo at 1.5


def test_weights_count_every_sample_per_part():
    pset = hand_set("free", parts=[0, 1, 1, 0])
    w = np.zeros((2, 2, NX * NY))
    w[:, :, pset.weight_cells] = pset.weights
    for k, (free, occupied) in enumerate(HAND_SAMPLES["free"]):
        part = [0, 1, 1, 0][k]
        for c in free:
            w[part, 1, c] -= 1
        if occupied is not None:
            w[part, 0, occupied] -= 1
    assert not w.any()
    assert pset.weights[1, 1, list(pset.weight_cells).index(cell(2, 2))] == 1  # readings 1: one free sample there
    assert pset.weights[0, 1, list(pset.weight_cells).index(cell(2, 2))] == 1  # reading 0: one


def brute_auc(pos, neg):
    pairs = list(itertools.product(pos, neg))
    return sum(1.0 if a > b else 0.5 if a == b else 0.0 for a, b in pairs) / len(pairs)


def brute_balanced_ll(pos, neg):
    c = lambda v: min(max(v, 1e-6), 1 - 1e-6)
    return (sum(math.log(c(v)) for v in pos) / len(pos) + sum(math.log(1 - c(v)) for v in neg) / len(neg)) / 2


def test_roc_auc_and_balanced_ll_equal_pair_enumeration_with_ties():
    rng = np.random.default_rng(3)
    for _ in range(30):
        pos = rng.integers(0, 5, rng.integers(1, 9)) / 4.0  # few values: many ties
        neg = rng.integers(0, 5, rng.integers(1, 9)) / 4.0
        assert ranking.roc_auc(pos, neg) == pytest.approx(brute_auc(pos, neg), abs=1e-12)
        assert ranking.balanced_ll(pos, neg) == pytest.approx(brute_balanced_ll(pos, neg), rel=1e-12)
    assert math.isnan(ranking.roc_auc([], [0.5])) and math.isnan(ranking.balanced_ll([0.5], []))
    assert ranking.LL_CLIP == MAP_SCORE_CLIP


@pytest.mark.parametrize("policy", ["drop", "free"])
def test_heldout_scores_equal_brute_force_on_the_hand_samples(policy):
    pset = hand_set(policy)
    rng = np.random.default_rng(7)
    maps = rng.integers(0, 5, (6, NY, NX)) / 4.0
    auc_many, ll_many = heldout.heldout_many(maps, pset)
    for k, m in enumerate(maps):
        flat = m.ravel()
        free = [flat[c] for f, _ in HAND_SAMPLES[policy] for c in f]
        occ = [flat[o] for _, o in HAND_SAMPLES[policy] if o is not None]
        auc, ll = heldout.heldout_scores(m, pset)
        assert auc == pytest.approx(brute_auc(occ, free), abs=1e-12)
        assert ll == pytest.approx(brute_balanced_ll(occ, free), rel=1e-12)
        assert auc_many[k] == pytest.approx(auc, abs=1e-12) and ll_many[k] == pytest.approx(ll, rel=1e-12)


def test_halves_score_each_part_alone():
    pset = hand_set("drop", parts=[0, 1, 0, 1])
    rng = np.random.default_rng(1)
    maps = rng.uniform(0, 1, (3, NY, NX))
    for part, readings in ((0, [0, 2]), (1, [1, 3])):
        auc, ll = heldout.heldout_many(maps, pset, part=part)
        for k, m in enumerate(maps):
            flat = m.ravel()
            free = [flat[c] for r in readings for c in HAND_SAMPLES["drop"][r][0]]
            occ = [flat[HAND_SAMPLES["drop"][r][1]] for r in readings if HAND_SAMPLES["drop"][r][1] is not None]
            assert auc[k] == pytest.approx(brute_auc(occ, free)) and ll[k] == pytest.approx(brute_balanced_ll(occ, free))
        fw = heldout.forward_ll_many(maps, pset, part=part)
        assert fw == pytest.approx([heldout.forward_ll(m, pset, part=part) for m in maps], rel=1e-12)


# ---------------------------------------------------------------- the forward model, plain Python

def plain_forward_ll(m, readings, cone_deg, rule, floor, max_range):
    """Every cell of the grid tested against every bin of every reading: no table, no arrays."""
    n_total = math.ceil(max_range)
    total = 0.0
    for cx, cy, th, s, no_echo in readings:
        n_bins = n_total if no_echo else min(math.floor(s) + 1, n_total)
        bins = [[] for _ in range(n_bins)]
        for iy in range(NY):
            for ix in range(NX):
                dx, dy = ix + 0.5 - cx, iy + 0.5 - cy
                r = math.hypot(dx, dy)
                along = math.cos(th) * dx + math.sin(th) * dy
                across = math.cos(th) * dy - math.sin(th) * dx
                alpha = 0.0 if r == 0 else abs(math.degrees(math.atan2(across, along)))
                if alpha <= cone_deg and int(math.floor(r)) < n_bins:
                    bins[int(math.floor(r))].append(m[iy][ix])
        q = []
        for cells in bins:
            if not cells:
                q.append(0.0)
            elif rule == "independent":
                prod = 1.0
                for p in cells:
                    prod *= 1.0 - p
                q.append(1.0 - prod)
            elif rule == "max":
                q.append(max(cells))
            else:
                q.append(sum(cells) / len(cells))
        like = 1.0
        for j in range(n_bins - (0 if no_echo else 1)):
            like *= 1.0 - q[j]
        if not no_echo:
            like *= q[n_bins - 1]
        total += math.log((1 - floor) * like + floor / (n_total + 1))
    return total / len(readings)


@pytest.mark.parametrize("rule", heldout.BIN_RULES)
@pytest.mark.parametrize("cone", [12.5, 30.0])
def test_forward_ll_equals_a_plain_python_model(rule, cone):
    rng = np.random.default_rng(11)
    readings = list(HAND) + [(rng.uniform(0, NX), rng.uniform(0, NY), rng.uniform(-math.pi, math.pi),
                              rng.uniform(0.2, R - 0.01), False) for _ in range(8)]
    cx, cy, th, s, ne = (np.array(v) for v in zip(*readings))
    pset = PredictionSet.build(cx, cy, th, s, ne, np.zeros(len(readings), np.int64), 1, R, NX, NY, "drop", cone)
    options = HeldoutOptions(cone_deg=cone, floor=0.05, bin_rule=rule)
    maps = rng.uniform(0, 1, (4, NY, NX))
    maps[0] = 0.5
    maps[1, 2, :] = 1.0  # certain cells: a bin's q of 1, a survival of 0 (the floor keeps it finite)
    many = heldout.forward_ll_many(maps, pset, options)
    for k, m in enumerate(maps):
        want = plain_forward_ll(m.tolist(), readings, cone, rule, 0.05, R)
        assert heldout.forward_ll(m, pset, options) == pytest.approx(want, rel=1e-12)
        assert many[k] == pytest.approx(want, rel=1e-12)


def test_forward_bins_hold_the_needed_bins_in_order():
    pset = hand_set()
    assert list(pset.n_bins) == [5, 4, 5, 4] and list(pset.echo) == [True, True, False, True]
    for k in range(4):
        b = pset.bin[pset.bin_offsets[k]:pset.bin_offsets[k + 1]]
        assert (np.diff(b) >= 0).all() and b.max() < pset.n_bins[k]
    # reading 0 along row 2 with a narrow cone: one cell per bin, the axis's
    rows = slice(pset.bin_offsets[0], pset.bin_offsets[1])
    assert list(pset.bin_cell[rows]) == [cell(i, 2) for i in range(5)] and list(pset.bin[rows]) == list(range(5))


# ---------------------------------------------------------------- properties

def wall_world():
    """A wall at column 6 of the 8 x 6 grid, readings from column 0 straight at it and at angles."""
    truth = np.zeros((NY, NX), dtype=bool)
    truth[:, 6] = True
    readings = []
    for cy in (0.5, 1.5, 2.5, 3.5, 4.5, 5.5):
        for th in (-0.3, 0.0, 0.3):
            s = (6.0 - 0.5) / math.cos(th)  # the wall's face at x = 6
            ey = cy + s * math.sin(th)
            if 0 <= ey < NY and s < R + 1:
                readings.append((0.5, cy, th, s, False))
    cx, cy, th, s, ne = (np.array(v) for v in zip(*readings))
    return truth, PredictionSet.build(cx, cy, th, s, ne, np.zeros(len(readings), np.int64), 1, 8.0, NX, NY,
                                      "drop", 12.5)


def test_a_map_equal_to_the_truth_predicts_better_than_an_unknown_map():
    truth, pset = wall_world()
    good = np.where(truth, 0.95, 0.05)[None]
    unknown = np.full((1, NY, NX), 0.5)
    inverted = 1.0 - good
    auc = [heldout.heldout_many(m, pset)[0][0] for m in (good, unknown, inverted)]
    ll = [heldout.heldout_many(m, pset)[1][0] for m in (good, unknown, inverted)]
    fw = [heldout.forward_ll_many(m, pset)[0] for m in (good, unknown, inverted)]
    assert auc == [1.0, 0.5, 0.0]
    assert ll[0] > ll[1] > ll[2] and ll[1] == pytest.approx(math.log(0.5))
    assert fw[0] > fw[1] > fw[2]
    for rule in heldout.BIN_RULES:
        o = HeldoutOptions(bin_rule=rule)
        assert heldout.forward_ll_many(good, pset, o)[0] > heldout.forward_ll_many(unknown, pset, o)[0]
    # the truth scores agree
    assert truth_auc(good[0], truth) == 1.0 and truth_auc(unknown[0], truth) == 0.5
    assert truth_ll(good[0], truth) > truth_ll(unknown[0], truth) == pytest.approx(math.log(0.5))


def test_floor_bounds_the_loss_of_a_confidently_wrong_map():
    truth, pset = wall_world()
    wrong = np.where(truth, 0.0, 1.0)[None]  # certain, and wrong everywhere
    for floor in (0.01, 0.2):
        fw = heldout.forward_ll_many(wrong, pset, HeldoutOptions(floor=floor))[0]
        assert fw == pytest.approx(math.log(floor / (pset.total_bins + 1)))


# ---------------------------------------------------------------- truth scores

def test_truth_auc_and_ll_equal_pair_enumeration_over_observable_cells():
    rng = np.random.default_rng(5)
    truth = rng.random((5, 7)) < 0.3
    observable = rng.random((5, 7)) < 0.7
    maps = rng.integers(0, 6, (5, 5, 7)) / 5.0
    auc_many = batched.truth_auc_many(maps, truth, observable)
    ll_many = batched.truth_ll_many(maps, truth, observable)
    for k, m in enumerate(maps):
        pos = m[truth & observable].tolist()
        neg = m[~truth & observable].tolist()
        assert truth_auc(m, truth, observable) == pytest.approx(brute_auc(pos, neg), abs=1e-12)
        assert truth_ll(m, truth, observable) == pytest.approx(brute_balanced_ll(pos, neg), rel=1e-12)
        assert auc_many[k] == pytest.approx(brute_auc(pos, neg), abs=1e-12)
        assert ll_many[k] == pytest.approx(brute_balanced_ll(pos, neg), rel=1e-12)
    assert truth_auc(maps[0], truth) == pytest.approx(brute_auc(maps[0][truth].tolist(), maps[0][~truth].tolist()))
    assert math.isnan(truth_auc(maps[0], np.zeros((5, 7), bool))) and np.isnan(
        batched.truth_ll_many(maps, np.zeros((5, 7), bool))).all()


def test_plain_mean_ll_would_be_the_map_score_again():
    """Why truth_ll is class-balanced: the plain mean is an affine function of the map score."""
    rng = np.random.default_rng(2)
    truth = rng.random((6, 6)) < 0.2
    m = rng.uniform(0, 1, (6, 6))
    p = np.clip(m, 1e-6, 1 - 1e-6)
    plain = np.mean(np.log(np.where(truth, p, 1 - p)))
    assert plain == pytest.approx((map_score(m, truth) / truth.size - 1.0) * math.log(2.0), rel=1e-12)


def test_options_are_checked():
    assert HeldoutOptions() == HeldoutOptions(12.5, 0.05, "independent")
    for bad, key in (({"cone_deg": 0}, "cone_deg"), ({"cone_deg": 91}, "cone_deg"), ({"floor": 0}, "floor"),
                     ({"floor": 1.0}, "floor"), ({"bin_rule": "sum"}, "bin_rule")):
        with pytest.raises(ParameterError, match=f"metrics.heldout.{key}"):
            HeldoutOptions(**bad)
