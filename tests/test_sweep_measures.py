"""The measure families' preparation (sweep.measures): log b in map a's frame, the saved inputs,
and the config's metrics.heldout options."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pandas as pd
import pytest

from sonargrid_cli.errors import InputError
from sonargrid_cli.geometry import sensor_readings
from sonargrid_cli.logs import SonarLog
from sonargrid_cli.metrics.heldout import HeldoutOptions
from sonargrid_cli.sweep import load_config
from sonargrid_cli.sweep.measures import MeasureOptions, load_inputs, prediction_sets, task_inputs, to_frame
from sonargrid_cli.sweep.prepare import prepare

from .test_sweep_run import make_config


def test_a_pose_of_b_mapped_into_a_frame_and_back():
    rng = np.random.default_rng(4)
    x, y, th = rng.uniform(-3000, 3000, 20), rng.uniform(-3000, 3000, 20), rng.uniform(-180, 180, 20)
    start_a, start_b = (1.0, 2.0, 30.0), (-0.5, 4.0, -100.0)
    ax, ay, ath = to_frame(x, y, th, start_b, start_a, 1000.0)
    bx, by, bth = to_frame(ax, ay, ath, start_a, start_b, 1000.0)
    np.testing.assert_allclose(np.c_[bx, by], np.c_[x, y], atol=1e-9)
    np.testing.assert_allclose(((bth - th + 180) % 360) - 180, 0, atol=1e-9)
    # the same world point both ways, in complex numbers: start + e^(i th_start) * position
    def world(start, px, py):
        return complex(start[0] * 1000, start[1] * 1000) + np.exp(1j * math.radians(start[2])) * complex(px, py)

    for i in range(5):
        assert abs(world(start_a, ax[i], ay[i]) - world(start_b, x[i], y[i])) < 1e-6
        assert ((ath[i] + start_a[2]) - (th[i] + start_b[2]) + 180.0) % 360.0 == pytest.approx(180.0)


def test_known_frame_change():
    # a starts at (1, 2) facing +x, b at (2, 2) facing +y: b's (1 m, 0) is the world's (2, 3), a's (1, 1)
    x, y, th = to_frame(np.array([1000.0]), np.array([0.0]), np.array([0.0]), (2.0, 2.0, 90.0), (1.0, 2.0, 0.0),
                        1000.0)
    assert (x[0], y[0], th[0]) == pytest.approx((1000.0, 1000.0, 90.0))


def _log(start, rows):
    frame = pd.DataFrame(rows, columns=["t_s", "x_mm", "y_mm", "th_deg", "sonar", "range_mm", "true_x_mm",
                                        "true_y_mm", "true_th_deg"])
    header = {"sonargrid-log": 1, "robot": "amigo-sh", "sonars": [[100.0, 0.0, 0.0], [0.0, 100.0, 90.0]],
              "max_range_mm": 5000.0, "start_pose": list(start)}
    return SonarLog(None, header, frame)


def test_task_inputs_are_log_b_in_map_a_frame():
    log_a = _log((1.0, 2.0, 0.0), [(0.0, 0.0, 0.0, 0.0, 0, 1000.0, 0.0, 0.0, 0.0)])
    log_b = _log((2.0, 2.0, 90.0), [(0.0, 0.0, 0.0, 0.0, 0, 1500.0, 0.0, 0.0, 0.0),
                                    (0.1, 1000.0, 0.0, 0.0, 1, 5000.0, 1000.0, 50.0, 2.0)])
    arrays, meta = task_inputs(log_b, log_a)
    np.testing.assert_allclose(arrays["odometry"], [[1000.0, 0.0, 90.0], [1000.0, 1000.0, 90.0]], atol=1e-9)
    np.testing.assert_allclose(arrays["true_poses"], [[1000.0, 0.0, 90.0], [950.0, 1000.0, 92.0]], atol=1e-9)
    assert list(arrays["sonar"]) == [0, 1] and list(arrays["range_mm"]) == [1500.0, 5000.0]
    np.testing.assert_array_equal(arrays["mounts"], log_b.mounts)
    assert meta == {"max_range_mm": 5000.0, "from_truth": True, "start_pose_a": [1.0, 2.0, 0.0],
                    "start_pose_b": [2.0, 2.0, 90.0]}


def test_prepare_saves_the_families_inputs_beside_the_tables(tmp_path):
    config = load_config(make_config(tmp_path, steps=40))
    inputs = prepare(config, table_dir=tmp_path / "tables")
    saved = load_inputs(tmp_path / "tables")
    assert set(saved) == {"heldout_b", "heldout_halves", "task_b"}
    assert (tmp_path / "tables" / "a" / "table.json").exists()  # the geometry tables as before
    arrays, meta = saved["task_b"]
    n_b = len(inputs.logs["b"])
    assert all(len(arrays[k]) == n_b for k in ("odometry", "true_poses", "sonar", "range_mm", "t_s"))
    assert meta["max_range_mm"] == 5000.0 and meta["from_truth"] is False  # this log has no true poses
    np.testing.assert_allclose(arrays["odometry"][:, 0], inputs.logs["b"].frame["x_mm"])  # same start: same frame
    assert isinstance(arrays["odometry"], np.memmap)
    want = prediction_sets(sensor_readings(inputs.logs["a"]), inputs.grid, 50.0, "drop", MeasureOptions(),
                           sensor_readings(inputs.logs["b"]))
    for name in ("heldout_b", "heldout_halves"):
        for field in ("sample_cell", "sample_occupied", "bin_cell", "bin", "weights", "part"):
            np.testing.assert_array_equal(getattr(saved[name], field), getattr(want[name], field), err_msg=field)
    halves = saved["heldout_halves"]
    assert halves.parts == 2 and set(np.unique(halves.part)) == {0, 1}
    assert halves.n_readings == len(inputs.logs["a"])  # every reading, the no-echo ones too
    assert saved["heldout_b"].sample_occupied.any() and (~saved["heldout_b"].sample_occupied).any()


BASE = """
name: t
logs:
  a: run-1.sonarlog
model: proposed
parameters:
  p4: [0.95, 0.98]
  p1: "1 - p4"
metrics:
  heldout:
"""


@pytest.mark.parametrize("text, fragment", [
    ("    cone_deg: 0\n", "sweep.yaml:10: metrics.heldout.cone_deg: must be in (0, 90] degrees (got 0.0)"),
    ("    floor: 1.5\n", "sweep.yaml:10: metrics.heldout.floor: must be in (0, 1) (got 1.5)"),
    ("    floor: x\n", "sweep.yaml:10: metrics.heldout.floor: expected a number (got 'x')"),
    ("    bin_rule: sum\n", "sweep.yaml:10: metrics.heldout.bin_rule:"),
    ("    cone: 10\n", "sweep.yaml:10: metrics.heldout.cone: unknown metrics.heldout key (did you mean 'cone_deg'?)"),
])
def test_heldout_option_errors_name_file_line_and_key(tmp_path, text, fragment):
    path = tmp_path / "sweep.yaml"
    path.write_text(textwrap.dedent(BASE).lstrip("\n") + text)
    with pytest.raises(InputError) as info:
        load_config(path, check_files=False)
    assert fragment in str(info.value), str(info.value)


def test_heldout_options_parsed_with_defaults(tmp_path):
    path = tmp_path / "sweep.yaml"
    path.write_text(textwrap.dedent(BASE).lstrip("\n") + "    bin_rule: max\n    floor: 0.1\n")
    cfg = load_config(path, check_files=False)
    assert cfg.metrics.heldout == HeldoutOptions(cone_deg=12.5, floor=0.1, bin_rule="max")
    assert cfg.to_dict()["metrics"]["heldout"] == {"cone_deg": 12.5, "floor": 0.1, "bin_rule": "max"}
    assert cfg.metrics.measure_options().heldout == cfg.metrics.heldout
    path.write_text(textwrap.dedent(BASE).lstrip("\n").replace("  heldout:\n", "  bins: 14\n"))
    assert load_config(path, check_files=False).metrics.heldout == HeldoutOptions()


TASK_BASE = BASE.replace("  heldout:\n", "")


@pytest.mark.parametrize("text, fragment", [
    ("  localisation: {particles: 0}\n", "sweep.yaml:9: metrics.localisation.particles: particles must be >= 1"),
    ("  localisation: {particle: 10}\n",
     "sweep.yaml:9: metrics.localisation.particle: unknown metrics.localisation key "
     "(did you mean 'particles'?)"),
    ("  navigation: {pairs: x}\n", "sweep.yaml:9: metrics.navigation.pairs: expected a whole number (got 'x')"),
    ("  navigation: {robot_radius_mm: -5}\n", "sweep.yaml:9: metrics.navigation.robot_radius_mm: robot_radius_mm"),
])
def test_task_truth_option_errors_name_file_line_and_key(tmp_path, text, fragment):
    path = tmp_path / "sweep.yaml"
    path.write_text(textwrap.dedent(TASK_BASE).lstrip("\n") + text)
    with pytest.raises(InputError) as info:
        load_config(path, check_files=False)
    assert fragment in str(info.value), str(info.value)


def test_task_truth_options_reach_the_workers_and_the_run_config(tmp_path):
    from sonargrid_cli.metrics.localisation import LocalisationOptions
    from sonargrid_cli.metrics.navigation import NavigationOptions

    path = tmp_path / "sweep.yaml"
    path.write_text(textwrap.dedent(TASK_BASE).lstrip("\n")
                    + "  localisation: {particles: 40, seed: 3}\n  navigation: {pairs: 10}\n")
    cfg = load_config(path, check_files=False)
    options = cfg.metrics.measure_options()
    assert options.localisation == LocalisationOptions(particles=40, seed=3)
    assert options.navigation == NavigationOptions(pairs=10)
    written = cfg.to_dict()["metrics"]
    assert written["localisation"]["particles"] == 40 and written["navigation"]["pairs"] == 10
    again = tmp_path / "again.yaml"  # a run's config.yaml is read back as a config
    import yaml

    again.write_text(yaml.safe_dump({**cfg.to_dict(), "name": "t"}))
    assert load_config(again, check_files=False).metrics.measure_options() == options
