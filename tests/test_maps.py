"""The geometry table and the compiled map kernel against the slow reference (eq. 6 per reading)."""

import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli.cli import main
from sonargrid_cli.errors import ParameterError
from sonargrid_cli.geometry import Grid, Readings, build_table, fit_grid, sensor_readings
from sonargrid_cli.logs import write_log
from sonargrid_cli.fusion.bayes import build_map
from sonargrid_cli.models import ParameterizedModel, StandardModel

from .reference import proposed_p, reference_map, standard_p
from .conftest import one_line_error

GRID = Grid(0.1, 24, 20, -1.0, -0.8)


def random_readings(rng, n, no_echo_rate=0.0):
    return Readings(rng.uniform(-0.8, 1.2, n), rng.uniform(-0.6, 1.0, n), rng.uniform(-math.pi, math.pi, n),
                    rng.uniform(0.05, 1.8, n), rng.random(n) < no_echo_rate)


def compare_with_reference(readings, model, model_p, policy, table_cone=None, table_region1=None):
    table = build_table(readings, GRID, table_cone or model.cone_deg, table_region1 or model.region1_halfwidth,
                        policy)
    em = build_map(table, model)
    expected, samples = reference_map(readings.x, readings.y, readings.heading, readings.range_m,
                                      readings.no_echo, GRID, model_p, policy)
    np.testing.assert_allclose(em.posterior(), expected, atol=1e-9)
    # and the evidence itself, where saturated posteriors could hide a difference
    ref_logodds = np.zeros(GRID.n_cells)
    for cell, values in samples.items():
        ref_logodds[cell] = sum(-math.inf if v == 0 else math.log(v / (1 - v)) for v in values)
    np.testing.assert_allclose(em.logodds, ref_logodds, rtol=1e-9, atol=1e-9)
    counts = np.zeros(GRID.n_cells, dtype=int)
    sums = np.zeros(GRID.n_cells)
    sq = np.zeros(GRID.n_cells)
    for cell, values in samples.items():
        counts[cell] = len(values)
        sums[cell] = sum(v - 0.5 for v in values)
        sq[cell] = sum((v - 0.5) ** 2 for v in values)
    np.testing.assert_array_equal(em.count, counts)
    np.testing.assert_allclose(em.total, sums, atol=1e-9)
    np.testing.assert_allclose(em.total_sq, sq, atol=1e-9)


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([6.0, 15.0, 40.0]), st.sampled_from([0.25, 1.0, 1.5]),
       st.sampled_from(["drop", "free"]))
def test_proposed_map_equals_reference(seed, p5, p3, policy):
    rng = np.random.default_rng(seed)
    readings = random_readings(rng, 12, no_echo_rate=0.25)
    model = ParameterizedModel(p1=0.03, p2=0.1, p3=p3, p4=0.97, p5=p5)
    compare_with_reference(readings, model,
                           lambda r, a, s, free: proposed_p(r, a, s, 0.03, 0.1, p3, 0.97, p5, free), policy,
                           table_cone=40.0, table_region1=1.5)  # a sweep's wide table serves a narrow model


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([10.0, 25.0]), st.sampled_from([20.0, 8.0]),
       st.sampled_from(["drop", "free"]))
def test_standard_map_equals_reference(seed, beta, max_range, policy):
    # max_range 8 cells (0.8 m) lies inside many readings: cells beyond R must say nothing
    rng = np.random.default_rng(seed)
    readings = random_readings(rng, 10, no_echo_rate=0.2)
    model = StandardModel(beta=beta, tolerance=0.5, max_occupied=0.98, max_range=max_range)
    compare_with_reference(readings, model,
                           lambda r, a, s, free: standard_p(r, a, s, beta, 0.5, 0.98, max_range, free), policy)


def test_standard_zero_cell_stays_zero_not_nan():
    # a sensor exactly at a cell centre, aiming along x: that cell gets P = 0 (r = 0, alpha = 0)
    grid = Grid(0.1, 10, 10, 0.0, 0.0)
    readings = Readings(np.array([0.55, 0.55]), np.array([0.55, 0.55]), np.array([0.0, 0.0]),
                        np.array([0.3, 0.3]), np.zeros(2, bool))
    model = StandardModel(beta=15, tolerance=0.5, max_occupied=0.98, max_range=50)
    post = build_map(build_table(readings, grid, 15, 0.5), model).posterior()
    assert post[5, 5] == 0.0
    assert not np.isnan(post).any()


@pytest.mark.parametrize("n", [150, 1000])
def test_long_runs_of_evidence_on_one_cell_fold_exactly(n):
    # n readings from one pose: the cells at r = s on the axis get P4 each time, the cells
    # near the sensor P1-ish each time; their odds leave [1e-150, 1e150] and are folded
    grid = Grid(0.1, 20, 20, 0.0, 0.0)
    readings = Readings(np.full(n, 0.05), np.full(n, 1.05), np.zeros(n), np.full(n, 1.0), np.zeros(n, bool))
    model = ParameterizedModel(p1=0.02, p2=0.15, p3=1.0, p4=0.98, p5=15)
    em = build_map(build_table(readings, grid, 15.0, 1.0), model, parts=2)
    # cell (ix, iy) = (10, 10): centre (1.05, 1.05), on the axis at r = 10 cells = s
    cell = 10 * 20 + 10
    assert em.count[cell] == n
    assert em.logodds[cell] == pytest.approx(n * math.log(0.98 / 0.02), rel=1e-12)
    folds = abs(em.part_logodds[0][cell]) / math.log(1e150)  # how often each half's odds were folded
    assert folds > 5 if n == 1000 else folds < 1  # both sides of the fold are exercised
    # a cell in Region 2: every reading gives the same value, so the sum is n times its logit
    near = 10 * 20 + 3  # centre (0.35, 1.05): r = 3 cells on the axis
    p = 0.02 + (0.5 - 0.15 - 0.02) * 3.0 / (10.0 - 1.0)
    assert em.logodds[near] == pytest.approx(n * math.log(p / (1 - p)), rel=1e-12)
    # the two halves hold half of the evidence each
    assert em.part_logodds[0][cell] == pytest.approx(em.part_logodds[1][cell], rel=1e-12)


def test_rows_sorted_by_alpha_so_narrow_cones_are_prefixes():
    rng = np.random.default_rng(3)
    table = build_table(random_readings(rng, 30), GRID, 40.0, 1.5)
    for k in range(table.n_readings):
        a = table.alpha[table.offsets[k]:table.offsets[k + 1]]
        assert np.all(np.diff(a) >= 0)
        assert np.all(a <= 40.0)


def test_table_refuses_a_model_beyond_it():
    table = build_table(random_readings(np.random.default_rng(1), 3), GRID, 15.0, 1.0)
    with pytest.raises(ParameterError, match="wider than the table"):
        build_map(table, ParameterizedModel(p5=20))
    with pytest.raises(ParameterError, match="Region 1"):
        build_map(table, ParameterizedModel(p3=1.5))


def test_table_save_load_memory_mapped(tmp_path):
    table = build_table(random_readings(np.random.default_rng(2), 20), GRID, 30.0, 1.0)
    table.save(tmp_path / "t")
    loaded = type(table).load(tmp_path / "t")
    assert isinstance(loaded.cell, np.memmap)
    np.testing.assert_array_equal(build_map(loaded, ParameterizedModel()).logodds,
                                  build_map(table, ParameterizedModel()).logodds)


def test_sensor_pose_composition():
    # robot at (1000, 0) mm facing +y; mount 0 at (70, 100) heading 90: sensor at (1000-100, 70), facing -x
    frame = pd.DataFrame({"t_s": [0.0], "x_mm": [1000.0], "y_mm": [0.0], "th_deg": [90.0], "sonar": [0],
                          "range_mm": [800.0]})
    from sonargrid_cli.logs import SonarLog
    log = SonarLog(None, {"sonargrid-log": 1, "robot": "x", "sonars": [[70, 100, 90]], "max_range_mm": 5000}, frame)
    r = sensor_readings(log)
    assert r.x[0] == pytest.approx(0.9) and r.y[0] == pytest.approx(0.07)
    assert math.cos(r.heading[0]) == pytest.approx(-1.0)
    ex, ey = r.end_points()
    assert ex[0] == pytest.approx(0.1) and ey[0] == pytest.approx(0.07)


def test_fit_grid_covers_points_and_centres_a_given_size():
    g = fit_grid(np.array([0.0, 3.0]), np.array([-1.0, 1.0]), 0.1)
    left, right, bottom, top = g.extent
    assert left < 0.0 and right > 3.0 and bottom < -1.0 and top > 1.0
    g2 = fit_grid(np.array([0.0, 3.0]), np.array([-1.0, 1.0]), 0.1, size=(100, 100))
    assert (g2.extent[0] + g2.extent[1]) / 2 == pytest.approx(1.5)
    assert (g2.extent[2] + g2.extent[3]) / 2 == pytest.approx(0.0)


# ----------------------------------------------------------------------------- the map command

HEADER = {"sonargrid-log": 1, "robot": "amigo-sh", "sonars": [[70, 100, 90], [144, 30, 15]], "max_range_mm": 5000}


def one_reading_log(path):
    frame = pd.DataFrame({"t_s": [0.04], "x_mm": [250.0], "y_mm": [-120.0], "th_deg": [20.0], "sonar": [1],
                          "range_mm": [1234.0]})
    write_log(path, HEADER, frame)
    return path


@pytest.mark.parametrize("model,sets", [("proposed", ["p5=20", "p3=0.75"]),
                                        ("standard", ["beta=12", "tolerance=0.5"])])
def test_map_of_one_reading_reproduces_p_occupied(tmp_path, model, sets):
    log_path = one_reading_log(tmp_path / "one.sonarlog")
    args = ["map", str(log_path), "--model", model, "--resolution", "0.05", "--size", "60x50",
            "--origin", "-0.5,-1.0", "--npy", str(tmp_path / "m.npy")]
    for s in sets:
        args += ["--set", s]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    grid_map = np.load(tmp_path / "m.npy")
    assert grid_map.shape == (50, 60) and grid_map.dtype == np.float64
    # independently: the sensor pose, then every cell centre's r and alpha
    th = math.radians(20.0)
    sx = 0.250 + math.cos(th) * 0.144 - math.sin(th) * 0.030
    sy = -0.120 + math.sin(th) * 0.144 + math.cos(th) * 0.030
    axis = th + math.radians(15.0)
    s = 1.234 / 0.05
    for iy in range(50):
        for ix in range(60):
            dx = (-0.5 + (ix + 0.5) * 0.05 - sx) / 0.05
            dy = (-1.0 + (iy + 0.5) * 0.05 - sy) / 0.05
            r = math.hypot(dx, dy)
            alpha = abs(math.degrees(math.atan2(math.cos(axis) * dy - math.sin(axis) * dx,
                                                math.cos(axis) * dx + math.sin(axis) * dy)))
            if model == "proposed":
                expected = proposed_p(r, alpha, s, 0.02, 0.15, 0.75, 0.98, 20)
            else:
                expected = standard_p(r, alpha, s, 12, 0.5, 0.98, 5.0 / 0.05)
            assert grid_map[iy, ix] == pytest.approx(expected, abs=1e-12), (ix, iy)


def test_map_writes_png(tmp_path):
    log_path = one_reading_log(tmp_path / "one.sonarlog")
    result = CliRunner().invoke(main, ["map", str(log_path), "--png", str(tmp_path / "m.png")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "m.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("extra,message", [
    (["--set", "p3=0"], "p3: p3 > 0 must hold (got p3=0)"),
    (["--set", "p5=0"], "p5: 0 < p5 <= 180 must hold"),
    (["--set", "p5=200"], "p5: 0 < p5 <= 180 must hold (got p5=200)"),
    (["--set", "p4=1.2"], "p4: 0.5 < p4 < 1 must hold"),
    (["--set", "p1=0"], "p1: 0 < p1 < 0.5 must hold"),
    (["--set", "beta=10"], "unknown parameter 'beta'"),
    (["--set", "p3"], "expected NAME=VALUE"),
    (["--set", "p3=abc"], "is not a number"),
    (["--size", "100"], "expected two values"),
    (["--sonars", "0,9"], "sonar 9 is not in the log's header"),
    (["--model", "standard", "--set", "max_occupied=1.5"], "max_occupied: 0 < max_occupied < 1 must hold"),
])
def test_map_bad_input_one_line_no_traceback(tmp_path, extra, message):
    log_path = one_reading_log(tmp_path / "one.sonarlog")
    result = CliRunner().invoke(main, ["map", str(log_path), *extra])
    one_line_error(result, message, code=result.exit_code if result.exit_code == 2 else 1)
    assert result.exception is None or isinstance(result.exception, SystemExit)


def test_map_missing_and_malformed_log(tmp_path):
    result = CliRunner().invoke(main, ["map", str(tmp_path / "missing.sonarlog")])
    assert result.exit_code == 1 and "no such log file" in result.output
    (tmp_path / "bad.sonarlog").write_text("# sonargrid-log: 1\n# robot: x\n")
    result = CliRunner().invoke(main, ["map", str(tmp_path / "bad.sonarlog")])
    assert result.exit_code == 1 and "missing the required key 'sonars'" in result.output
    assert isinstance(result.exception, SystemExit)


def test_interleaved_parts_are_the_maps_of_even_and_odd_firing_cycles():
    rng = np.random.default_rng(11)
    base = random_readings(rng, 12)
    cycle = np.arange(12) // 3  # a ring of three transducers: cycles 0,0,0,1,1,1,...
    readings = Readings(base.x, base.y, base.heading, base.range_m, base.no_echo, cycle)
    model = ParameterizedModel(p5=25)
    em = build_map(build_table(readings, GRID, 25.0, 1.0), model, parts=2)
    for part in (0, 1):
        pick = np.flatnonzero(cycle % 2 == part)
        expected, _ = reference_map(readings.x[pick], readings.y[pick], readings.heading[pick],
                                    readings.range_m[pick], readings.no_echo[pick], GRID,
                                    lambda r, a, s, free: proposed_p(r, a, s, 0.02, 0.15, 1.0, 0.98, 25, free))
        np.testing.assert_allclose(em.part_posterior(part), expected, atol=1e-9)
    whole = build_map(build_table(readings, GRID, 25.0, 1.0), model)
    np.testing.assert_allclose(em.posterior(), whole.posterior(), atol=1e-12)


def test_map_switches_any_rules_option_and_refuses_one_it_lacks(tmp_path):
    """`--option NAME` reaches the rule as the registry lists its options (here ros-layer's
    clear_on_max_reading, on a log of no-echo readings: the map differs, and equals the rule's own build)."""
    from sonargrid_cli.fusion import rules
    from sonargrid_cli.logs import read_log
    from sonargrid_cli.mapping import grid_for_log, model_for_log

    from .synthetic import room_log

    room = read_log(room_log(tmp_path / "room.sonarlog", 30, seed=3))
    frame = room.frame.copy()
    frame.loc[frame.index[::3], "range_mm"] = room.header["max_range_mm"]  # a third: no echo
    log = tmp_path / "a.sonarlog"
    write_log(log, room.header, frame)
    out = {}
    for name, extra in (("plain", []), ("clear", ["--option", "clear_on_max_reading"])):
        result = CliRunner().invoke(main, ["map", str(log), "--model", "ros", "--fusion", "ros-layer",
                                           "--max-range-policy", "free", "--npy", str(tmp_path / f"{name}.npy"),
                                           *extra])
        assert result.exit_code == 0, result.output
        out[name] = np.load(tmp_path / f"{name}.npy")
    assert "ros-layer+clear_on_max_reading fusion" in result.output
    sonar_log = read_log(log)
    grid = grid_for_log(sonar_log, 0.1, None, None)
    model = model_for_log("ros", {}, sonar_log, 0.1)
    table = build_table(sensor_readings(sonar_log), grid, model.cone_deg, model.region1_halfwidth, "free")
    want = rules.get("ros-layer").build(table, model, clear_on_max_reading=True).posterior()
    np.testing.assert_array_equal(out["clear"], want)
    assert not np.array_equal(out["clear"], out["plain"])
    bad = CliRunner().invoke(main, ["map", str(log), "--option", "gro"])  # bayes has none
    one_line_error(bad, "fusion 'bayes' has no option 'gro' (it has none)", code=2)


def test_map_sets_a_rules_numeric_option_and_refuses_a_wrong_value(tmp_path):
    """`--option NAME=VALUE` reaches HIMM's kernel: I+ and I- doubled with the ceiling doubled
    double every certainty value before the clamps, so the map shown (CV / ceiling) is the same;
    I+ alone raised to the ceiling makes every echo cell certain occupied."""
    from .synthetic import room_log

    log = room_log(tmp_path / "room.sonarlog", 30, seed=3)
    out = {}
    for name, extra in (("plain", []), ("doubled", ["--option", "increment=6", "--option", "decrement=2.0",
                                                    "--option", "ceiling=30"]),
                        ("sure", ["--option", "increment=15"])):
        result = CliRunner().invoke(main, ["map", str(log), "--fusion", "himm", "--npy", str(tmp_path / f"{name}.npy"),
                                           *extra])
        assert result.exit_code == 0, result.output
        out[name] = np.load(tmp_path / f"{name}.npy")
        assert {"plain": "himm fusion", "doubled": "himm+ceiling=30.0+decrement=2.0+increment=6.0 fusion",
                "sure": "himm+increment=15.0 fusion"}[name] in result.output
    np.testing.assert_array_equal(out["doubled"], out["plain"])
    assert np.any((out["sure"] == 1.0) & (out["plain"] < 1.0))
    for option, words in (("increment=lots", "fusion 'himm' option increment: expected a number (got 'lots')"),
                          ("ceiling=-1", "fusion 'himm' option ceiling: must be > 0 (got -1)"),
                          ("increment", "increment of fusion 'himm' is no switch: give its value")):
        bad = CliRunner().invoke(main, ["map", str(log), "--fusion", "himm", "--option", option])
        one_line_error(bad, words, code=2)


def test_a_table_that_serves_a_model_gives_the_map_of_its_own_table(tmp_path):
    """Figure 6's maps walk log a's table, which is a sweep's (wider than theirs), or a table of the
    same extent: ``map_table`` gives the map ``map_log`` builds with a table of the model's own
    extent, to the bit; a table narrower than the model is refused."""
    from sonargrid_cli.geometry import build_table, sensor_readings
    from sonargrid_cli.logs import read_log
    from sonargrid_cli.mapping import grid_for_log, map_log, map_table, serves

    from .synthetic import room_log

    room_log(tmp_path / "a.sonarlog")
    log = read_log(tmp_path / "a.sonarlog")
    grid = grid_for_log(log, 0.1)
    standard = StandardModel(beta=15.0, tolerance=1.0, max_occupied=0.98, max_range=50.0)
    proposed = ParameterizedModel(p1=0.02, p2=0.15, p3=1.0, p4=0.98, p5=15.0)
    first = map_log(log, standard, grid)
    wide = build_table(sensor_readings(log), grid, 40.0, 1.5)  # a sweep's widest P5 and P3
    for model in (standard, proposed):
        own = map_log(log, model, grid).posterior
        for table in (first.table, wide):
            shared = map_table(table, model)
            assert shared.table is table
            np.testing.assert_array_equal(shared.posterior, own)
    wider = ParameterizedModel(p1=0.02, p2=0.15, p3=1.0, p4=0.98, p5=25.0)
    assert serves(wide, wider) and not serves(first.table, wider)
    with pytest.raises(ValueError, match="extent"):
        map_table(first.table, wider)
