"""MRPT's sonar insertion (models/mrpt.py, models/mrpt_raster.py) against a slow port of MRPT's code.

The reference below is written from MRPT/mrpt
``modules/mrpt_maps/src/maps/COccupancyGridMap2D_insert.cpp`` (``internal_insertObservation``,
the ``CObservationRange`` branch, lines 800-1290 of the fetched HEAD) statement by statement,
in plain Python with a dict of cell levels, so that it shares no code with the compiled
raster: a grid MRPT grows to hold every cell (indices are floor of the position in cells),
``A = phi - aperture / 2`` (948), the triangle's two fixed-point walks (1058-1208), the
chord's ``nSteps + 1`` points (1275), free level max(1, p2l(maxFreenessUpdateCertainty)) for
echoes and no-echo readings alike (70, 1049/1126/1203), occupied 3 max(1, p2l(p_occ)) (71).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli.errors import ParameterError
from sonargrid_cli.fusion import rules
from sonargrid_cli.fusion.bayes import build_map, build_maps
from sonargrid_cli.geometry import Grid, Readings, build_table
from sonargrid_cli.models import MrptModel, registry
from sonargrid_cli.models.mrpt import p2l
from sonargrid_cli.models.mrpt_raster import raster_rows

GRID = Grid(0.1, 30, 26, -0.4, -0.3)
FR = 9


def lrint(v):
    """C's lrint in the default rounding mode: the nearest integer, halves to even (Python's round)."""
    return int(round(v))


def mrpt_updates(px, py, phi, s, free, aperture, centred):
    """{(cx, cy): [chord hits, triangle hits]} of one reading, MRPT's insertion transliterated.

    px, py, s in cells (resolution 1), phi and aperture in radians.
    """
    hits = {}

    def free_cell(cx, cy):  # updateCell_fast_free
        hits.setdefault((cx, cy), [0, 0])[1] += 1

    def occ_cell(cx, cy):  # updateCell_fast_occupied
        hits.setdefault((cx, cy), [0, 0])[0] += 1

    A = phi if centred else phi - 0.5 * aperture
    dA_2 = 0.5 * aperture
    theR = 0.5 * s if free else s  # invalidAsFree: min(maxDistanceInsertion, 0.5 * last_valid_range)
    if theR < 1:
        return hits
    theR -= 1
    P0 = [px, py]
    P1 = [px + math.cos(A - dA_2) * theR, py + math.sin(A - dA_2) * theR]
    P2 = [px + math.cos(A + dA_2) * theR, py + math.sin(A + dA_2) * theR]
    if P2[1] < P1[1]:
        P1, P2 = P2, P1
    if P2[1] < P0[1]:
        P0, P2 = P2, P0
    if P1[1] < P0[1]:
        P0, P1 = P1, P0
    c = lambda v: math.floor(v)  # noqa: E731 (x2idx on a grid grown to hold the reading)
    P0c, P1c, P2c = (c(P0[0]), c(P0[1])), (c(P1[0]), c(P1[1])), (c(P2[0]), c(P2[1]))
    if P0c[1] == P2c[1] == P1c[1]:
        for ccx in range(min(P0c[0], P1c[0], P2c[0]), max(P0c[0], P1c[0], P2c[0]) + 1):
            free_cell(ccx, P0c[1])
    else:
        P1b = [P0[0] + (P1[1] - P0[1]) * (P2[0] - P0[0]) / (P2[1] - P0[1]), P1[1]]
        P1bc = (c(P1b[0]), c(P1b[1]))
        Acx01, Acy01, Acx01b = P1c[0] - P0c[0], P1c[1] - P0c[1], P1bc[0] - P0c[0]
        inv = 1.0 / (max(abs(Acx01), abs(Acy01), abs(Acx01b)) + 1)
        frAcx01, frAcy01, frAcx01b = (lrint((a * 512) * inv) for a in (Acx01, Acy01, Acx01b))
        R1 = {"cx": P0c[0], "cy": P0c[1], "frX": P0c[0] * 512, "frY": P0c[1] * 512}
        frAx_R1 = frAx_R2 = 0
        frAy_R1 = frAcy01
        if P0c[1] != P1c[1]:
            R2 = dict(R1)
            if P1[0] < P1b[0]:
                frAx_R1, frAx_R2 = frAcx01, frAcx01b
            else:
                frAx_R1, frAx_R2 = frAcx01b, frAcx01
        else:
            R2 = {"cx": P1c[0], "cy": P1c[1], "frX": P1c[0] * 512}
        last = None
        while True:
            if last != R1["cy"]:
                last = R1["cy"]
                for ccx in range(R1["cx"], R2["cx"] + 1):
                    free_cell(ccx, R1["cy"])
            R1["frX"] += frAx_R1
            R1["frY"] += frAy_R1
            R2["frX"] += frAx_R2
            R1["cx"], R1["cy"], R2["cx"] = R1["frX"] // 512, R1["frY"] // 512, R2["frX"] // 512
            if not R1["cy"] < P1c[1]:
                break
        Acx12, Acy12, Acx1b2 = P2c[0] - P1c[0], P2c[1] - P1c[1], P2c[0] - P1bc[0]
        inv = 1.0 / (max(abs(Acx12), abs(Acy12), abs(Acx1b2)) + 1)
        frAcx12, frAcy12, frAcx1b2 = (lrint((a * 512) * inv) for a in (Acx12, Acy12, Acx1b2))
        frAy_R1 = frAcy12 or 2 * 512
        if P1[0] < P1b[0]:
            R1 = {"cx": P1c[0], "cy": P1c[1]}
            R2 = {"cx": P1bc[0], "cy": P1bc[1]}
            frAx_R1, frAx_R2 = frAcx12, frAcx1b2
        else:
            R1 = {"cx": P1bc[0], "cy": P1bc[1]}
            R2 = {"cx": P1c[0], "cy": P1c[1]}
            frAx_R1, frAx_R2 = frAcx1b2, frAcx12
        R1["frX"], R1["frY"], R2["frX"] = R1["cx"] * 512, R1["cy"] * 512, R2["cx"] * 512
        last = None
        while True:
            if last != R1["cy"]:
                last = R1["cy"]
                for ccx in range(R1["cx"], R2["cx"] + 1):
                    free_cell(ccx, R1["cy"])
            R1["frX"] += frAx_R1
            R1["frY"] += frAy_R1
            R2["frX"] += frAx_R2
            R1["cx"], R1["cy"], R2["cx"] = R1["frX"] // 512, R1["frY"] // 512, R2["frX"] // 512
            if not R1["cy"] <= P2c[1]:
                break
    if not free:
        theR += 1
        Q1 = (c(px + math.cos(A - dA_2) * theR), c(py + math.sin(A - dA_2) * theR))
        Q2 = (c(px + math.cos(A + dA_2) * theR), c(py + math.sin(A + dA_2) * theR))
        if Q1 == Q2:
            occ_cell(*Q1)
        else:
            AcxE, AcyE = Q2[0] - Q1[0], Q2[1] - Q1[1]
            nSteps = max(abs(AcxE), abs(AcyE)) + 1
            inv = 1.0 / nSteps
            frAcxE, frAcyE = lrint((AcxE * 512) * inv), lrint((AcyE * 512) * inv)
            cx, cy = Q1
            frX, frY = cx * 512, cy * 512
            for _ in range(nSteps + 1):
                occ_cell(cx, cy)
                frX += frAcxE
                frY += frAcyE
                cx, cy = frX // 512, frY // 512
    return hits


def reference_map(readings, grid, model):
    """Posterior (ny, nx) of MRPT's insertion under Bayes: each reading's levels per cell summed, as P = sigmoid(L / 16)."""
    p_occ = model.max_occupancy_update_certainty
    p_free = model.max_freeness_update_certainty or p_occ
    l_free, l_occ = max(1, p2l(p_free)), 3 * max(1, p2l(p_occ))
    logodds = np.zeros(grid.shape)
    for k in range(len(readings)):
        hits = mrpt_updates((readings.x[k] - grid.x0) / grid.resolution, (readings.y[k] - grid.y0) / grid.resolution,
                            readings.heading[k], readings.range_m[k] / grid.resolution, bool(readings.no_echo[k]),
                            math.radians(2 * model.half_aperture), bool(model.centred_cone))
        for (cx, cy), (chord, triangle) in hits.items():
            if 0 <= cx < grid.nx and 0 <= cy < grid.ny:
                p = 1 / (1 + math.exp(-(chord * l_occ - triangle * l_free) / 16))
                logodds[cy, cx] += math.log(p / (1 - p))
    return 1 / (1 + np.exp(-logodds))


def random_readings(rng, n):
    """Sensors anywhere near the grid (some outside it), any heading, ranges 0.05-2.5 m, a fifth no-echo."""
    return Readings(rng.uniform(-0.6, 2.8, n), rng.uniform(-0.5, 2.4, n), rng.uniform(-math.pi, math.pi, n),
                    rng.uniform(0.05, 2.5, n), rng.random(n) < 0.2)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.0, 1.0]), st.sampled_from([4.0, 10.0, 15.0, 40.0]),
       st.sampled_from([(0.55, 0.0), (0.65, 0.0), (0.8, 0.6)]))
def test_maps_equal_the_port_of_mrpts_insertion(seed, centred, half_aperture, certainties):
    rng = np.random.default_rng(seed)
    readings = random_readings(rng, 25)
    model = MrptModel(half_aperture=half_aperture, max_occupancy_update_certainty=certainties[0],
                      max_freeness_update_certainty=certainties[1], centred_cone=centred)
    table = build_table(readings, GRID, 5.0, 0.5, "free")  # narrower than the cone: the raster needs no rows
    np.testing.assert_allclose(build_map(table, model).posterior(), reference_map(readings, GRID, model),
                               rtol=0, atol=1e-12)


def test_the_cone_lies_clockwise_of_the_axis_unless_centred():
    # sensor at the centre of cell (3, 13) aiming +x, 10 cells, aperture 20: MRPT fills
    # [-20, 0] degrees (cells at y <= the sensor's row), the correction [-10, 10]
    readings = Readings(np.array([3.5]), np.array([13.5]), np.array([0.0]), np.array([10.0]), np.zeros(1, bool))
    table = build_table(readings, Grid(1.0, 30, 26), 5.0, 0.5)
    # the chord's ends at 10 cells: 13.5 - 10 sin 20 = 10.08 and 13.5 (off-centre),
    # 13.5 -+ 10 sin 10 = 11.76, 15.24 (centred)
    for centred, rows in ((0, {10, 11, 12, 13}), (1, {11, 12, 13, 14, 15})):
        offsets, cell, chord, triangle = raster_rows(table, 20.0, centred)
        assert set((cell // 30).tolist()) == rows
        assert np.all(cell % 30 >= 3)


def test_the_chord_marks_some_cells_twice():
    # MRPT's chord walk takes nSteps + 1 points of nSteps = max(|dx|, |dy|) + 1 cells' span:
    # steps shorter than a cell, so some cell is met twice (insert.cpp:1275)
    readings = Readings(np.array([3.5]), np.array([13.5]), np.array([0.0]), np.array([10.0]), np.zeros(1, bool))
    _, cell, chord, triangle = raster_rows(build_table(readings, Grid(1.0, 30, 26), 5.0, 0.5), 20.0, 1)
    # chord from (13.35, 11.76) to (13.35, 15.24): cells (13, 11)..(13, 15), dy = 4, 5 steps of 0.8 cell, 6 points
    on_chord = {int(c): int(h) for c, h in zip(cell, chord) if h}
    assert sorted(on_chord) == [11 * 30 + 13, 12 * 30 + 13, 13 * 30 + 13, 14 * 30 + 13, 15 * 30 + 13]
    assert sum(on_chord.values()) == 6 and max(on_chord.values()) == 2
    assert not np.any(chord[triangle > 0])  # the triangle ends a cell short of the chord here


def test_a_no_echo_reading_frees_half_its_range_with_the_ordinary_certainty():
    # a no-echo reading of 10 cells: MRPT frees to 0.5 x 10 - 1 = 4 cells, no chord, at p2l(p_free)
    readings = Readings(np.array([3.5]), np.array([13.5]), np.array([0.0]), np.array([10.0]), np.ones(1, bool))
    table = build_table(readings, Grid(1.0, 30, 26), 5.0, 0.5, "free")
    _, cell, chord, triangle = raster_rows(table, 20.0, 1)
    assert not chord.any() and (cell % 30).max() == 7  # 3.5 + 4 = 7.5
    post = build_map(table, MrptModel(centred_cone=1.0)).posterior()
    assert post[13, 5] == pytest.approx(1 / (1 + math.exp(10 / 16)))  # p2l(0.65) = round(16 logit(82/127)) = 10
    assert p2l(0.65) == 10


def test_batched_and_other_rules_build_the_raster():
    rng = np.random.default_rng(7)
    readings = random_readings(rng, 20)
    table = build_table(readings, GRID, 5.0, 0.5, "free")
    models = [MrptModel(half_aperture=h, centred_cone=c, max_occupancy_update_certainty=p)
              for h, c, p in ((10.0, 0.0, 0.65), (10.0, 0.0, 0.8), (10.0, 1.0, 0.65), (15.0, 0.0, 0.55))]
    many = build_maps(table, models, parts=2)
    for k, m in enumerate(models):
        np.testing.assert_array_equal(many.posteriors()[k], build_map(table, m, parts=2).posterior())
        np.testing.assert_allclose(many.posteriors()[k], reference_map(readings, GRID, m), atol=1e-12)
    ds = rules.get("dempster-shafer")
    np.testing.assert_array_equal(ds.build_many(table, models).posteriors()[2], ds.build(table, models[2]).posterior())


def test_defaults_are_mrpts_and_say_so():
    entry = registry.get("mrpt")
    assert MrptModel().half_aperture == 10.0 and entry.defaults["half_aperture"] == 10.0
    assert "CObservationRange.h" in entry.sources() and "ours" in entry.sources()
    with pytest.raises(ParameterError, match="centred_cone"):
        MrptModel(centred_cone=0.5)
