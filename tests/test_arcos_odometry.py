"""Odometry integration as ARIA's ArRobot::processMotorPacket does it."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli import arcos
from sonargrid_cli.arcos import OdometryIntegrator, Pose, Sip
from sonargrid_cli.arcos.odometry import unwrap_heading_delta, unwrap_xy_delta
from sonargrid_cli.errors import InputError, SonargridError
from sonargrid_cli.logs.robots import load_robot

DEG_PER_UNIT = 360 / 4096  # the firmware's heading unit (arcos.md, "Headings")


def test_unwrap_xy_rule():
    assert unwrap_xy_delta(0x1000) == 0x1000  # boundary stays
    assert unwrap_xy_delta(-0x1000) == -0x1000
    assert unwrap_xy_delta(0x7FCE) == -50
    assert unwrap_xy_delta(0x7000) == -0x1000
    assert unwrap_xy_delta(0x0005 - 0x7FFB) == 10
    assert unwrap_xy_delta(-0x1001) == -0x1001 + 0x8000


def test_unwrap_xy_two_ifs_in_a_row_as_aria():
    # ARIA applies "d > 0x1000: d -= 0x8000" and then "d < -0x1000: d += 0x8000",
    # so a difference in (0x1000, 0x7000) goes down and straight back up.
    assert unwrap_xy_delta(0x1001) == 0x1001
    assert unwrap_xy_delta(0x6FFF) == 0x6FFF


@settings(max_examples=300, deadline=None)
@given(st.integers(-0x1000, 0x1000), st.integers(0, 0x7FFF))
def test_unwrap_xy_recovers_every_physical_step(step, start):
    end = (start + step) & 0x7FFF
    assert unwrap_xy_delta(end - start) == step


def test_unwrap_heading_rule():
    assert unwrap_heading_delta(0) == 0
    assert unwrap_heading_delta(4095) == -1
    assert unwrap_heading_delta(-4095) == 1
    assert unwrap_heading_delta(2047) == 2047
    assert unwrap_heading_delta(2048) == -2048


def test_first_sip_anchors_the_pose():
    odo = OdometryIntegrator(1.0)
    assert not odo.anchored
    assert odo.update(12345, 777, 300) == Pose(0.0, 0.0, 0.0)
    assert odo.anchored
    assert odo.encoder_pose == Pose(12345.0, 777.0, pytest.approx(300 * DEG_PER_UNIT))


def test_x_wraps_at_15_bits():
    odo = OdometryIntegrator(1.0)
    odo.update(0x7FF0, 0, 0)
    assert odo.update(0x0010, 0, 0).x_mm == 32.0  # forward across the wrap
    assert odo.update(0x7FF8, 0, 0).x_mm == 8.0  # and back
    # bit 15 is ignored, as ARIA masks with 0x7FFF
    assert odo.update(0xFFF8, 0, 0).x_mm == 8.0


def test_y_wraps_at_15_bits_through_the_sip_vector():
    odo = OdometryIntegrator(1.0)
    odo.update(100, 0, 0)
    vector = arcos.decode_sip(
        bytes.fromhex(
            "fa fb 2c 32 64 00 ce ff 00 04 c8 00 c8 00 82 00 00 00 00 1f 00 00 02 00 dc 05"
            " 01 88 13 00 00 00 00 00 82 00 00 00 00 00 00 00 00 81 00 66 b8"
        )
    )
    pose = odo.update_sip(vector)  # same x, y from 0 to 0x7FCE = -50, th from 0 to 1024
    assert pose.x_mm == 0.0
    assert pose.y_mm == -50.0
    assert pose.th_deg == pytest.approx(1024 * DEG_PER_UNIT)  # ~90 deg


def test_many_steps_over_several_wraps():
    odo = OdometryIntegrator(1.0)
    x = 0
    odo.update(x, 0, 0)
    for _ in range(100):  # 100 steps of 1000 units = 100000 = 3 wraps and a bit
        x += 1000
        pose = odo.update(x & 0x7FFF, 0, 0)
    assert pose.x_mm == 100000.0


def test_heading_wraps_at_4096():
    odo = OdometryIntegrator(1.0)
    odo.update(0, 0, 4090)
    pose = odo.update(0, 0, 6)  # +12 units across 4096
    assert pose.th_deg == pytest.approx(12 * DEG_PER_UNIT)
    pose = odo.update(0, 0, 4000)  # -102 units from 6
    assert pose.th_deg == pytest.approx(-90 * DEG_PER_UNIT)


def test_heading_stays_in_minus_180_180():
    odo = OdometryIntegrator(1.0)
    th = 0
    odo.update(0, 0, th)
    for _ in range(40):
        th = (th + 200) % 4096
        pose = odo.update(0, 0, th)
        assert -180.0 < pose.th_deg <= 180.0
    # 8000 units = 8000 / 4096 turns = 703.125 deg, shown as 703.125 - 720
    assert pose.th_deg == pytest.approx(703.125 - 720.0)


def test_4096_units_are_exactly_one_turn():
    assert arcos.TRUE_ANGLE_CONV * 4096 == 2 * math.pi
    assert arcos.angle_conv_for("true") == arcos.TRUE_ANGLE_CONV
    assert arcos.angle_conv_for("aria", load_robot("amigo-sh")) == 0.00153
    odo = OdometryIntegrator(1.0)
    odo.update(0, 0, 0)
    for k in range(1, 9):  # a full turn in steps of 512 units (45 deg)
        pose = odo.update(0, 0, (512 * k) % 4096)
    assert pose.th_deg == 0.0 and odo.encoder_pose.th_deg == 0.0
    odo.update(0, 0, 1)
    assert odo.pose.th_deg == pytest.approx(360 / 4096)
    with pytest.raises(SonargridError, match="true, aria"):
        arcos.angle_conv_for("degrees")


@pytest.mark.parametrize("last, new, delta", [
    (2040, -2040, 16),       # +179.3 to -179.3 deg: 16 units forward across +180
    (-2040, 2040, -16),      # the same backwards
    (4090, 6, 12),           # across 0 in unsigned units
    (0, 2047, 2047),         # just short of half a turn stays as it is
    (0, 2048, -2048),        # half a turn is read as -2048 ([-2048, 2048))
    (-1024, 1024, -2048),
    (100, 100, 0),
])
def test_heading_deltas_wrap_across_plus_minus_180(last, new, delta):
    assert unwrap_heading_delta(new - last) == delta
    odo = OdometryIntegrator(1.0)
    odo.update(0, 0, last)
    assert odo.update(0, 0, new).th_deg == pytest.approx(math.remainder(delta * 360 / 4096, 360)
                                                         if delta != -2048 else 180.0)


def test_deltas_are_not_rotated_by_the_current_heading():
    # The robot already turned its motion into odometric x/y: after turning to
    # 90 deg, moving along +y of the odometric frame is +y for ARIA too.
    odo = OdometryIntegrator(1.0)
    odo.update(0, 0, 0)
    odo.update(0, 0, 1024)
    pose = odo.update(0, 500, 1024)
    assert pose.x_mm == 0.0 and pose.y_mm == 500.0


def test_pose_is_relative_to_the_first_sip_heading():
    # ARIA's encoder transform maps the first encoder pose to (0, 0, 0): a robot
    # that starts at heading 90 deg and moves along odometric +y moves forward,
    # i.e. along +x of the pose.
    odo = OdometryIntegrator(1.0, angle_conv=2 * math.pi / 4096)
    odo.update(1000, 1000, 1024)
    pose = odo.update(1000, 1300, 1024)
    assert pose.x_mm == pytest.approx(300.0)
    assert pose.y_mm == pytest.approx(0.0, abs=1e-9)
    assert pose.th_deg == 0.0
    assert odo.encoder_pose.y_mm == 1300.0
    assert odo.encoder_pose.th_deg == pytest.approx(90.0)


# DistConvFactor and AngleConvFactor as ARIA's params/amigo.p, amigo-sh.p and p3dx.p give them;
# headings are true (2 pi / 4096) unless read as ARIA does (its parameter files' 0.00153)
@pytest.mark.parametrize("name, factor", [("amigo", 0.5083), ("amigo-sh", 1.0), ("p3dx", 0.485)])
def test_profile_factors_follow_arias_parameter_files(name, factor):
    odo = OdometryIntegrator.for_robot(load_robot(name))
    assert odo.dist_conv == factor
    assert odo.angle_conv == 2 * math.pi / 4096
    assert OdometryIntegrator.for_robot(load_robot(name), "aria").angle_conv == 0.00153
    odo.update(0, 0, 0)
    pose = odo.update(1000, -200 & 0x7FFF, 0)
    assert pose.x_mm == pytest.approx(1000 * factor)
    assert pose.y_mm == pytest.approx(-200 * factor)
    profile = load_robot(name)
    assert OdometryIntegrator.for_robot(profile).dist_conv == profile.conversion("distance")


def test_reset_and_validation():
    odo = OdometryIntegrator(0.5083)
    odo.update(10, 10, 10)
    odo.update(20, 10, 10)
    odo.reset()
    assert not odo.anchored and odo.pose == Pose(0.0, 0.0, 0.0)
    assert odo.update(500, 500, 500) == Pose(0.0, 0.0, 0.0)
    for bad in (0, -1.0, float("nan"), "1"):
        with pytest.raises(SonargridError):
            OdometryIntegrator(bad)


@settings(max_examples=200, deadline=None)
@given(
    start=st.tuples(st.integers(0, 0x7FFF), st.integers(0, 0x7FFF), st.integers(0, 4095)),
    steps=st.lists(
        st.tuples(st.integers(-0x1000, 0x1000), st.integers(-0x1000, 0x1000), st.integers(-2048, 2047)),
        max_size=30,
    ),
    factor=st.sampled_from([0.5083, 1.0]),
)
def test_integrated_pose_matches_unwrapped_sum(start, steps, factor):
    """Small true motions, sent as wrapped counters, integrate back exactly."""
    odo = OdometryIntegrator(factor, angle_conv=2 * math.pi / 4096)
    x, y, th = start
    odo.update(x, y, th)
    tx = ty = tth = 0
    for dx, dy, dth in steps:
        x, y, th = x + dx, y + dy, th + dth
        tx, ty, tth = tx + dx, ty + dy, tth + dth
        pose = odo.update(x & 0x7FFF, y & 0x7FFF, th % 4096)
    if steps:
        th0 = 2 * math.pi * start[2] / 4096
        ex = factor * (math.cos(th0) * tx + math.sin(th0) * ty)
        ey = factor * (-math.sin(th0) * tx + math.cos(th0) * ty)
        assert pose.x_mm == pytest.approx(ex, abs=1e-6)
        assert pose.y_mm == pytest.approx(ey, abs=1e-6)
        want_th = math.remainder(360.0 * tth / 4096, 360.0)
        got = math.remainder(pose.th_deg - want_th, 360.0)
        assert abs(got) < 1e-6
        assert -180.0 < pose.th_deg <= 180.0
        assert odo.encoder_pose.x_mm == pytest.approx(factor * (start[0] + tx))


def test_update_sip_uses_raw_fields():
    odo = OdometryIntegrator(1.0)
    odo.update_sip(Sip(x=1, y=2, th=0))
    assert odo.update_sip(Sip(x=11, y=2, th=0)) == Pose(10.0, 0.0, 0.0)


def _profile(tmp_path, extra: str) -> Path:
    path = tmp_path / "bot.yaml"
    path.write_text("name: bot\nsonars: [[0, 0, 0]]\nconversions: {distance: 1.0}\n" + extra)
    return path


def test_a_profiles_angle_factor_is_how_aria_reads_and_true_headings_ignore_it(tmp_path):
    path = _profile(tmp_path, "angle_conv_factor: 0.002\n")
    odo = OdometryIntegrator.for_robot(load_robot(path), "aria")
    odo.update(0, 0, 0)
    assert odo.update(0, 0, 500).th_deg == pytest.approx(math.degrees(1.0))  # 500 x 0.002 rad
    odo = OdometryIntegrator.for_robot(load_robot(path))
    odo.update(0, 0, 0)
    assert odo.update(0, 0, 512).th_deg == pytest.approx(45.0)  # an eighth of 4096 units


def test_a_profile_without_a_factor_gets_arias_built_in_default(tmp_path):
    assert OdometryIntegrator.for_robot(load_robot(_profile(tmp_path, "")), "aria").angle_conv == 0.001534


@pytest.mark.parametrize("extra, words", [
    ("angle_conv_factor: .nan\n", "positive finite"),
    ("angle_conv_factor: 0\n", "positive finite"),
    ("angle_conv_factor: fast\n", "positive finite"),
    ("angle_conv_factor: 0.002\nconversions: {distance: 1.0, angle: 0.002}\n", "not both"),
])
def test_a_bad_angle_factor_is_one_error_naming_the_file(tmp_path, extra, words):
    path = _profile(tmp_path, extra)
    if "conversions" in extra:
        path.write_text("name: bot\nsonars: [[0, 0, 0]]\n" + extra)
    with pytest.raises(InputError, match=words) as info:
        OdometryIntegrator.for_robot(load_robot(path))
    assert "bot.yaml" in str(info.value)
