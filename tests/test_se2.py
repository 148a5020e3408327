"""One pose check for every pose a user gives (drive file, log header, CLI option)."""

from __future__ import annotations

import math

import pytest

from sonargrid_cli.se2 import check_pose

from .conftest import one_line_error, run_cli


def test_a_good_pose_comes_back_as_floats():
    assert check_pose([1, 2.5, -90]) == (1.0, 2.5, -90.0)


@pytest.mark.parametrize("bad", [[1, 2], [1, 2, 3, 4], "1,2,3", [1, "a", 3], [1, True, 3], None, 5,
                                 [math.nan, 0, 0], [0, math.inf, 0], [10 ** 400, 0, 0]])
def test_bad_poses_are_refused_with_the_reason(bad):
    with pytest.raises(ValueError, match=r"x_m, y_m, th_deg"):
        check_pose(bad)


def test_simulate_refuses_a_drive_with_a_nan_start_pose(tmp_path):
    drive = tmp_path / "nan.yaml"
    drive.write_text("start_pose: [.nan, 2.0, 0.0]\nsegments:\n  - {v_mm_s: 100, w_deg_s: 0, duration_s: 1}\n")
    result = run_cli("simulate", "--drive", drive, "--out", tmp_path / "out")
    one_line_error(result, str(drive), "start_pose", "finite")


def test_in_frame_and_out_of_frame_are_inverse_and_match_by_hand():
    import numpy as np

    from sonargrid_cli.se2 import in_frame, out_of_frame, wrap_deg_array

    origin = (1.0, 2.0, math.pi / 2)  # at (1, 2), facing +y
    assert np.allclose(in_frame(origin, 1.0, 3.0), (1.0, 0.0))  # 1 m ahead of it
    assert np.allclose(out_of_frame(origin, 1.0, 0.0), (1.0, 3.0))
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-5, 5, 50), rng.uniform(-5, 5, 50)
    back = out_of_frame(origin, *in_frame(origin, x, y))
    assert np.allclose(back, (x, y))
    th = rng.uniform(-3, 3, 50)  # one frame per point
    bx, by = in_frame((x, y, th), *out_of_frame((x, y, th), 0.3, -0.2))
    assert np.allclose(bx, 0.3) and np.allclose(by, -0.2)
    assert list(wrap_deg_array([-180.0, 180.0, 190.0, -190.0, 540.0])) == [180.0, 180.0, -170.0, 170.0, 180.0]
