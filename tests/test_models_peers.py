"""The peers' sonar models (Moravec-Elfes, ROS range_sensor_layer, MRPT) against their published formulas.

These tests call each module's compiled ``*_reading`` / ``*_cell`` pair directly, as the
map kernel does. MRPT's cells come from its raster (``tests/test_mrpt_raster.py`` checks it
against a port of MRPT's insertion); here only the value of a cell's hits.
"""

import math

import numpy as np
import pytest

from sonargrid_cli.errors import ParameterError
from sonargrid_cli.models import registry
from sonargrid_cli.models.elfes import ElfesModel, elfes_cell, elfes_reading
from sonargrid_cli.models.mrpt import MrptModel, mrpt_cell, mrpt_reading, p2l
from sonargrid_cli.models.ros import RosRangeModel, ros_cell, ros_reading

FUNCTIONS = {"elfes": (elfes_reading, elfes_cell), "ros": (ros_reading, ros_cell)}


def p_of(model, r, alpha, s, free=False, compiled=True):
    """P(s|O) of one cell, through the model's reading and cell functions (as accumulate_map)."""
    reading, cell = FUNCTIONS[model.name]
    if not compiled:  # the plain Python of the same functions
        reading, cell = getattr(reading, "py_func", reading), getattr(cell, "py_func", cell)
    c = np.empty((registry.get(model.name).n_coefficients, 1))
    reading(model.params(), float(s), free, c[:, 0])
    return cell(c, 0, float(r), float(alpha))


def sigmoid(x):
    return 1.0 / (1.0 + math.exp(-x))


@pytest.mark.parametrize("name", ["proposed", "standard", "elfes", "ros", "mrpt"])
def test_each_model_states_the_coefficients_its_reading_writes(name):
    """n_coefficients is exactly what the reading function writes: fewer would let the compiled
    kernels write past the array (numba checks no bounds), more would carry dead values."""
    entry = registry.get(name)
    reading = getattr(entry.reading, "py_func", entry.reading)  # plain Python: indexes are checked
    params = registry.make_model(name, **registry.fill_log_facts(name, {}, 50.0, 0.1)).params()
    written = np.zeros(entry.n_coefficients, bool)
    for s in (0.5, 3.0, 20.0, 49.0):
        for free in (False, True):
            out = np.full(entry.n_coefficients, np.nan)
            reading(params, s, free, out)  # an IndexError here: the count is too small
            written |= ~np.isnan(out)
    assert written.all(), f"{name}: coefficients {np.flatnonzero(~written).tolist()} are never written"


# --- Moravec and Elfes --------------------------------------------------------------------

ELFES_DEFAULT = ElfesModel()  # half_beam 15, epsilon 1, r_min 0, weights 0.96


def test_elfes_empty_region_hand_computed():
    # s = 10, epsilon = 1: E_r = 1 - (r / 9)^2 on [0, 9); P = 0.5 - 0.96 / 2 * E_r * E_a
    assert p_of(ELFES_DEFAULT, 0.0, 0.0, 10) == pytest.approx(0.02)  # E = 1: 0.5 - 0.48
    assert p_of(ELFES_DEFAULT, 4.5, 0.0, 10) == pytest.approx(0.14)  # E_r = 1 - 0.25: 0.5 - 0.48 * 0.75
    # alpha = 7.5 of 15: E_a = 1 - 0.5^2 = 0.75; E = 0.5625: 0.5 - 0.48 * 0.5625 = 0.23
    assert p_of(ELFES_DEFAULT, 4.5, 7.5, 10) == pytest.approx(0.23)
    assert p_of(ELFES_DEFAULT, 9.0, 0.0, 10) == pytest.approx(0.5)  # E_r(R - epsilon) = 0 (band edge: O_r = 0)


def test_elfes_occupied_band_hand_computed():
    # O_r = 1 - ((r - 10) / 1)^2 on [9, 11]; P = 0.5 + 0.48 * O_r * O_a
    assert p_of(ELFES_DEFAULT, 10.0, 0.0, 10) == pytest.approx(0.98)
    assert p_of(ELFES_DEFAULT, 10.5, 0.0, 10) == pytest.approx(0.86)  # 0.5 + 0.48 * 0.75
    assert p_of(ELFES_DEFAULT, 9.5, 7.5, 10) == pytest.approx(0.77)  # 0.5 + 0.48 * 0.75 * 0.75
    assert p_of(ELFES_DEFAULT, 11.01, 0.0, 10) == 0.5
    assert p_of(ELFES_DEFAULT, 10.0, 15.0, 10) == 0.5  # O_a(omega / 2) = 0
    assert p_of(ELFES_DEFAULT, 10.0, 16.0, 10) == 0.5


def test_elfes_minimum_range_and_free_reading():
    m = ElfesModel(r_min=2.0)
    # E_r = 1 - ((r - 2) / (10 - 1 - 2))^2: 1 at r = 2, 0.75 at r = 5.5; nothing inside r_min
    assert p_of(m, 1.0, 0.0, 10) == 0.5
    assert p_of(m, 2.0, 0.0, 10) == pytest.approx(0.02)
    assert p_of(m, 5.5, 0.0, 10) == pytest.approx(0.14)
    # free: the empty region runs to s (E_r = 1 - (r / 10)^2), no band
    assert p_of(ELFES_DEFAULT, 5.0, 0.0, 10, free=True) == pytest.approx(0.14)
    assert p_of(ELFES_DEFAULT, 10.0, 0.0, 10, free=True) == 0.5


def test_elfes_weights_scale_each_side():
    m = ElfesModel(empty_weight=0.5, occupied_weight=0.8)
    assert p_of(m, 0.0, 0.0, 10) == pytest.approx(0.25)  # 0.5 - 0.5 / 2
    assert p_of(m, 10.0, 0.0, 10) == pytest.approx(0.9)  # 0.5 + 0.8 / 2


# --- ROS range_sensor_layer ---------------------------------------------------------------

ROS_DEFAULT = RosRangeModel()  # max_angle 15, phi_v 1.2 m, resolution 0.1 m / cell


def ros_delta(phi_m):
    """The layer's delta(phi), phi in metres, phi_v = 1.2."""
    return 1 - (1 + math.tanh(2 * (phi_m - 1.2))) / 2


def test_ros_zones_hand_computed():
    # s = 20 cells = 2 m; band = resolution * s = 2 cells: near r < 16, rising r < 18, band r < 22
    # r = 6 cells = 0.6 m: delta = 1 - (1 + tanh(-1.2)) / 2 = 1 - (1 - 0.833655) / 2 = 0.916828
    assert ros_delta(0.6) == pytest.approx(0.916828, abs=1e-6)
    assert p_of(ROS_DEFAULT, 6.0, 0.0, 20) == pytest.approx((1 - 0.916828) / 2, abs=1e-6)  # 0.041586
    # r = 12 cells = phi_v: tanh(0) = 0, delta = 1/2: (1 - 0.5) / 2 = 0.25
    assert p_of(ROS_DEFAULT, 12.0, 0.0, 20) == pytest.approx(0.25)
    # alpha = 7.5 of 15: gamma = 1 - 0.25 = 0.75, lambda = 0.375: (1 - 0.375) / 2 = 0.3125
    assert p_of(ROS_DEFAULT, 12.0, 7.5, 20) == pytest.approx(0.3125)
    # r = 17 (rising zone): lambda = delta(1.7) = 1 - (1 + tanh(1)) / 2 = 0.119203, x = (17 - 16) / 2
    lam = ros_delta(1.7)
    assert lam == pytest.approx(0.119203, abs=1e-6)
    assert p_of(ROS_DEFAULT, 17.0, 0.0, 20) == pytest.approx(lam * 0.5 * 0.25 + (1 - lam) * 0.5)  # 0.455299
    # r = 20 (the echo): J = 0, lambda = delta(2.0) = 1 - (1 + tanh(1.6)) / 2 = 0.039166: 0.5 + lambda / 2
    assert p_of(ROS_DEFAULT, 20.0, 0.0, 20) == pytest.approx(0.5 + ros_delta(2.0) / 2)  # 0.519583
    assert ros_delta(2.0) == pytest.approx(0.039166, abs=1e-6)
    # r = 21: J = -0.5: lambda * (1 - 0.125 - 0.5) + 0.5
    assert p_of(ROS_DEFAULT, 21.0, 0.0, 20) == pytest.approx(ros_delta(2.1) * 0.375 + 0.5)  # 0.509974
    assert p_of(ROS_DEFAULT, 22.0, 0.0, 20) == 0.5
    assert p_of(ROS_DEFAULT, 20.0, 15.0, 20) == 0.5  # gamma(max_angle) = 0
    assert p_of(ROS_DEFAULT, 20.0, 15.5, 20) == 0.5


def test_ros_zone_edges_are_continuous():
    # (1 - lambda) / 2 at r = s - 2 band, 0.5 at r = s - band and r = s + band
    for r in (16.0, 18.0):
        below, above = p_of(ROS_DEFAULT, r - 1e-9, 3.0, 20), p_of(ROS_DEFAULT, r, 3.0, 20)
        assert below == pytest.approx(above, abs=1e-6)
    assert p_of(ROS_DEFAULT, 18.0, 3.0, 20) == pytest.approx(0.5)
    assert p_of(ROS_DEFAULT, 22.0 - 1e-9, 3.0, 20) == pytest.approx(0.5)


def test_ros_band_scales_with_resolution():
    m = RosRangeModel(resolution=0.05)  # band = 0.05 * 40 = 2 cells; 40 cells = 2 m
    assert p_of(m, 40.0, 0.0, 40) == pytest.approx(0.5 + ros_delta(2.0) / 2)
    assert p_of(m, 42.0, 0.0, 40) == 0.5
    assert m.region1_halfwidth == pytest.approx(0.05 * 50)
    assert ROS_DEFAULT.region1_halfwidth == pytest.approx(5.0)  # 0.1 x max_range 50


def test_ros_clear_on_max_reading():
    # the layer feeds sensor = 0 to every cell it updates for a cleared reading
    assert p_of(ROS_DEFAULT, 10.0, 5.0, 20, free=True) == 0.0
    assert p_of(ROS_DEFAULT, 20.0, 0.0, 20, free=True) == 0.5
    assert p_of(ROS_DEFAULT, 10.0, 16.0, 20, free=True) == 0.5


# --- MRPT COccupancyGridMap2D -----------------------------------------------------------

MRPT_DEFAULT = MrptModel()  # half_aperture 10, maxOccupancyUpdateCertainty 0.65
# p2l(0.65): j = int(0.65 * 127) = 82; round(16 * ln(82 / 45)) = round(9.601) = 10
P_FREE = sigmoid(-10 / 16)  # 1 / (1 + e^0.625) = 0.348645
P_OCC = sigmoid(3 * 10 / 16)  # 1 / (1 + e^-1.875) = 0.867036


def mrpt_p(model, chord_hits, triangle_hits, compiled=True):
    """P(s|O) of a cell one reading's raster hit so often, as the kernels compute it."""
    reading, cell = mrpt_reading, mrpt_cell
    if not compiled:
        reading, cell = reading.py_func, cell.py_func
    c = np.empty((registry.get("mrpt").n_coefficients, 1))
    reading(model.params(), 20.0, False, c[:, 0])
    return cell(c, 0, float(chord_hits), float(triangle_hits))


def test_mrpt_p2l_matches_its_table():
    assert p2l(0.65) == 10
    assert p2l(0.8) == 22  # j = 101: round(16 * ln(101 / 26)) = round(21.71)
    assert p2l(0.5) == 0  # j = 63: round(16 * ln(63 / 64)) = round(-0.25) = 0
    assert p2l(1.0) == 127  # clamped to the int8 cell
    assert P_FREE == pytest.approx(0.348645, abs=1e-6)
    assert P_OCC == pytest.approx(0.867036, abs=1e-6)


@pytest.mark.parametrize("compiled", [True, False])
def test_mrpt_hits_hand_computed(compiled):
    assert mrpt_p(MRPT_DEFAULT, 0, 1, compiled) == pytest.approx(P_FREE)
    assert mrpt_p(MRPT_DEFAULT, 1, 0, compiled) == pytest.approx(P_OCC)
    assert mrpt_p(MRPT_DEFAULT, 2, 0, compiled) == pytest.approx(sigmoid(60 / 16))  # a double chord hit: level 60
    assert mrpt_p(MRPT_DEFAULT, 0, 2, compiled) == pytest.approx(sigmoid(-20 / 16))
    assert mrpt_p(MRPT_DEFAULT, 1, 1, compiled) == pytest.approx(sigmoid(20 / 16))  # 0.777300
    # maxFreenessUpdateCertainty 0.8: p2l = 22, P = 1 / (1 + e^(22 / 16)) = 0.201813; the chord keeps 0.65
    m = MrptModel(max_freeness_update_certainty=0.8)
    assert mrpt_p(m, 0, 1, compiled) == pytest.approx(0.201813, abs=1e-6)
    assert mrpt_p(m, 1, 0, compiled) == pytest.approx(P_OCC)


# --- validation ----------------------------------------------------------------------------

@pytest.mark.parametrize(("cls", "key", "value", "words"), [
    (ElfesModel, "half_beam", 0.0, "0 < half_beam <= 180"),
    (ElfesModel, "half_beam", 181.0, "0 < half_beam <= 180"),
    (ElfesModel, "epsilon", 0.0, "> 0"),
    (ElfesModel, "r_min", -1.0, ">= 0"),
    (ElfesModel, "empty_weight", 1.0, "0 < empty_weight < 1"),
    (ElfesModel, "occupied_weight", 0.0, "0 < occupied_weight < 1"),
    (ElfesModel, "epsilon", float("nan"), "finite"),
    (RosRangeModel, "max_angle", 0.0, "0 < max_angle <= 180"),
    (RosRangeModel, "phi_v", -0.1, ">= 0"),
    (RosRangeModel, "resolution", 0.0, "0 < resolution <= 0.5"),
    (RosRangeModel, "resolution", 0.6, "0 < resolution <= 0.5"),
    (RosRangeModel, "max_range", 0.0, "> 0"),
    (RosRangeModel, "phi_v", float("inf"), "finite"),
    (MrptModel, "half_aperture", 90.0, "0 < half_aperture < 90"),
    (MrptModel, "max_occupancy_update_certainty", 0.4, "0.5 <= max_occupancy_update_certainty < 0.9370"),
    (MrptModel, "max_occupancy_update_certainty", 0.94, "overflows"),
    (MrptModel, "max_freeness_update_certainty", 0.3, "[0.5, 1]"),
    (MrptModel, "centred_cone", 2.0, "0 (MRPT's cone) or 1"),
])
def test_parameters_are_validated(cls, key, value, words):
    with pytest.raises(ParameterError) as info:
        cls(**{key: value})
    assert key in str(info.value) and words in str(info.value)


def test_mrpt_accepts_certainty_below_the_overflow():
    # p = 0.93: j = 118, p2l = 41, 3 x 41 = 123 fits the int8 cell
    m = MrptModel(max_occupancy_update_certainty=0.93)
    assert p2l(0.93) == 41
    assert mrpt_p(m, 1, 0) == pytest.approx(sigmoid(123 / 16))


def test_models_offer_what_maps_needs():
    for m, cone, region1, n in [(ELFES_DEFAULT, 15.0, 1.0, 5), (ROS_DEFAULT, 15.0, 5.0, 4),
                                (MRPT_DEFAULT, 10.0, math.sqrt(2), 4), (MrptModel(centred_cone=1), 10.0, math.sqrt(2), 4)]:
        assert m.cone_deg == cone and m.region1_halfwidth == pytest.approx(region1)
        assert m.params().shape == (n,) and m.params().dtype == np.float64


# --- the spec's structural properties -----------------------------------------------------

MODELS = {
    "elfes": ELFES_DEFAULT,
    "elfes_rmin": ElfesModel(half_beam=25.0, epsilon=2.0, r_min=1.5, empty_weight=0.7, occupied_weight=0.9),
    "ros": ROS_DEFAULT,
    "ros_fine": RosRangeModel(max_angle=20.0, phi_v=0.5, resolution=0.05, max_range=80.0),
}


def empty_and_band(m, r, s):
    """Whether (r, s) lies in the model's empty region, its occupied band (on the axis's terms)."""
    if m.name == "elfes":
        return m.r_min <= r < s - m.epsilon, abs(r - s) <= m.epsilon
    if m.name == "ros":
        return r < s * (1 - m.resolution), s * (1 - m.resolution) <= r < s * (1 + m.resolution)
    raise AssertionError(f"no regions for {m.name}")


@pytest.mark.parametrize("name", sorted(MODELS))
@pytest.mark.parametrize("s", [0.5, 3.0, 12.3, 40.0])
def test_structural_properties(name, s):
    m = MODELS[name]
    reach = s + m.region1_halfwidth
    for free in (False, True):
        for r in np.linspace(0.0, reach + 3.0, 61):
            values = [p_of(m, r, a, s, free) for a in np.linspace(0.0, m.cone_deg, 13)]
            assert all(0.0 <= v <= 1.0 for v in values)
            assert p_of(m, r, m.cone_deg + 0.01, s, free) == 0.5
            assert p_of(m, r, 180.0, s, free) == 0.5
            if r > reach or (free and r >= s):
                assert all(v == 0.5 for v in values)
            empty, band = empty_and_band(m, r, s)
            if empty or free:
                assert all(v <= 0.5 for v in values)
            elif band:
                assert all(v >= 0.5 for v in values)
            # monotone non-increasing towards 0.5 in alpha
            gaps = np.abs(np.array(values) - 0.5)
            assert np.all(np.diff(gaps) <= 1e-15)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_compiled_matches_plain_python(name):
    m = MODELS[name]
    for s in (2.0, 17.5):
        for free in (False, True):
            for r in np.linspace(0.0, s + m.region1_halfwidth + 1, 23):
                for a in (0.0, m.cone_deg / 3, m.cone_deg):
                    assert p_of(m, r, a, s, free) == pytest.approx(p_of(m, r, a, s, free, compiled=False),
                                                                   rel=0, abs=1e-15)


@pytest.mark.parametrize("name", ["proposed", "standard", "elfes", "ros", "mrpt"])
def test_every_default_says_where_it_comes_from(name):
    """A "default" row is read as the tool's or the authors' choice: each default names its source
    (authors, the tool's own file, or ours), and the help line carries it."""
    entry = registry.get(name)
    for p in entry.parameter_specs:
        if p.default is not None:
            assert p.source.split(":")[0] in {"authors", "authors (the paper)", "ours", "MRPT", "navigation_layers"}, p
            assert p.source in entry.help()


def test_a_plugin_default_without_a_source_is_printed_so():
    spec = registry.Parameter("x", 1.0, "", "x", "a toy's")
    assert spec.source == ""
    entry = registry.ModelEntry("toyhelp", type("T", (), {"name": "toyhelp"}), (spec,), (), lambda v: (1.0, 1.0),
                                mrpt_reading, mrpt_cell)
    assert entry.help().endswith("(defaults: x: source not stated)")
