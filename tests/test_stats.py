"""sonargrid stats: per-sonar facts of hand-made logs whose numbers are worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from sonargrid_cli.analysis import stats as st
from sonargrid_cli.cli import main
from sonargrid_cli.logs.sonarlog import parse_log

HEADER = """# sonargrid-log: 1
# robot: toy
# sonars:
# - [0, 0, 0]
# - [0, 0, 30]
# max_range_mm: 5000
# used_sonars: [0, 1]
"""


def _log_text(rows, extra_header: str = "", truth: bool = False) -> str:
    cols = "t_s,x_mm,y_mm,th_deg,sonar,range_mm" + (",true_x_mm,true_y_mm,true_th_deg" if truth else "")
    return HEADER + extra_header + cols + "\n" + "".join(",".join(map(str, r)) + "\n" for r in rows)


def _two_sonar_rows():
    """Sonar 0 at t = 0..4 s reads 1000, 2000, 3000, 4000, 5000 (the last: no echo);
    sonar 1 at t = 0.5..4.5 s reads 5000 four times and 1500 once."""
    rows = []
    for k, (r0, r1) in enumerate(zip([1000, 2000, 3000, 4000, 5000], [5000, 5000, 1500, 5000, 5000])):
        rows.append((k, 0, 0, 0, 0, r0))
        rows.append((k + 0.5, 0, 0, 0, 1, r1))
    return rows


def test_per_sonar_table_by_hand():
    log = parse_log(_log_text(_two_sonar_rows()))
    t = st.sonar_stats(log)
    assert list(t.index) == [0, 1]
    assert t.loc[0, "readings"] == 5 and t.loc[1, "readings"] == 5
    assert t.loc[0, "no_echo"] == pytest.approx(0.2)
    assert t.loc[1, "no_echo"] == pytest.approx(0.8)
    assert t.loc[0, "rate_hz"] == pytest.approx(1.0)  # 4 intervals over 4 s
    # echoes of sonar 0: 1000..4000 mm; linear quantiles 1000 + p * 3000
    for q in st.QUANTILES:
        assert t.loc[0, f"q{q:02d}_mm"] == pytest.approx(1000 + q / 100 * 3000)
    assert t.loc[1, "q50_mm"] == 1500 and t.loc[1, "q05_mm"] == 1500
    assert t.loc[1, "mode_mm"] == 1500 and t.loc[1, "mode_share"] == pytest.approx(0.2)
    assert t.loc[0, "mount_deg"] == 0 and t.loc[1, "mount_deg"] == 30


def test_a_sonar_without_echoes_has_no_quantiles():
    rows = [(k, 0, 0, 0, 0, 5000) for k in range(3)]
    t = st.sonar_stats(parse_log(_log_text(rows)))
    assert t.loc[0, "no_echo"] == 1.0 and math.isnan(t.loc[0, "q50_mm"])
    assert t.loc[1, "readings"] == 0 and math.isnan(t.loc[1, "no_echo"])


def test_straight_mask_by_hand():
    # ten readings at heading 0, then ten at 10 deg: with a window of 4 (readings i-2 .. i+1)
    # the windows of readings 8, 9, 10 and 11 straddle the turn
    rows = [(k, 0, 0, 0 if k < 10 else 10, k % 2, 1000) for k in range(20)]
    mask = st.straight_mask(parse_log(_log_text(rows)), window=4, max_turn_deg=2.0)
    expected = np.ones(20, dtype=bool)
    expected[[9, 10, 11]] = False  # reading 8's window is 6..9: all at 0 deg
    assert mask.tolist() == expected.tolist()
    # the default window of 16: readings 8 .. 2 + 16 - 1 = readings whose window 
    # (i-8 .. i+7) holds both 9 and 10
    mask16 = st.straight_mask(parse_log(_log_text(rows)))
    assert mask16.tolist() == [i < 3 or i > 17 for i in range(20)]


def test_straight_mask_unwraps_the_heading():
    heads = [179.5, 180, -179.5, -179, 179.8, -179.9]  # spread 1.5 deg across +-180
    rows = [(k, 0, 0, h, 0, 1000) for k, h in enumerate(heads)]
    assert st.straight_mask(parse_log(_log_text(rows)), window=16).all()


def test_straight_restricts_everything_but_the_rate():
    rows = [(k, 0, 0, 0 if k < 10 else 30, 0, 5000 if k >= 10 else 1000) for k in range(20)]
    log = parse_log(_log_text(rows))
    mask = np.arange(20) < 10
    t = st.sonar_stats(log, mask)
    assert t.loc[0, "readings"] == 10 and t.loc[0, "no_echo"] == 0.0
    assert t.loc[0, "rate_hz"] == pytest.approx(1.0)


WORLD = """name: wall
walls:
  - {from: [2, -10], to: [2, 10]}
"""


def test_incidence_against_a_wall(tmp_path):
    world_path = tmp_path / "wall.yaml"
    world_path.write_text(WORLD)
    from sonargrid_cli.formats.world import load_world

    # sonar 0 looks straight at the wall x = 2 (incidence 0, 2 m), sonar 1 at 30 deg (2 / cos 30)
    rows = [(0, 0, 0, 0, 0, 2000), (0.5, 0, 0, 0, 1, 5000), (1, 0, 0, 0, 0, 2000), (1.5, 0, 0, 0, 1, 2310)]
    log = parse_log(_log_text(rows, "# start_pose: [0, 0, 0]\n"))
    placed = st.place_readings(log, load_world(world_path))
    assert placed.incidence_deg[[0, 2]] == pytest.approx([0, 0], abs=1e-9)
    assert placed.incidence_deg[[1, 3]] == pytest.approx([30, 30])
    assert placed.wall_m[1] == pytest.approx(2 / math.cos(math.radians(30)))
    t = st.incidence_stats(log, placed)
    assert t.loc[0.0, "readings"] == 2 and t.loc[0.0, "echo_share"] == 1.0
    assert t.loc[30.0, "readings"] == 2 and t.loc[30.0, "echo_share"] == 0.5
    assert t.loc[10.0, "readings"] == 0
    # the start pose moves the log in the world: turned by 90 deg nothing is ahead
    turned = st.place_readings(log, load_world(world_path), start_pose=(0, 0, 90))
    assert not np.isfinite(turned.wall_m[0])


def test_compare_differences():
    a = pd.DataFrame({"mount_deg": [0.0], "no_echo": [0.2], "q50_mm": [2000.0]}, index=pd.Index([0], name="sonar"))
    b = pd.DataFrame({"mount_deg": [0.0], "no_echo": [0.5], "q50_mm": [2200.0]}, index=pd.Index([0], name="sonar"))
    c = st.compare(a, b, ("real", "sim"))
    assert c.loc[0, "no_echo_diff"] == pytest.approx(0.3)
    assert c.loc[0, "q50_mm_rel"] == pytest.approx(0.1)
    assert c.loc[0, "no_echo_real"] == 0.2 and c.loc[0, "no_echo_sim"] == 0.5


# ---------------------------------------------------------------------------- CLI


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_cli_table_and_csv(tmp_path):
    log = _write(tmp_path, "a.sonarlog", _log_text(_two_sonar_rows()))
    csv = tmp_path / "a.csv"
    result = CliRunner().invoke(main, ["stats", str(log), "--csv", str(csv)])
    assert result.exit_code == 0, result.output
    assert "no_echo" in result.output and "0.200" in result.output and "0.800" in result.output
    table = pd.read_csv(csv, index_col="sonar")
    assert table.loc[0, "q50_mm"] == pytest.approx(2500)
    assert table.loc[1, "no_echo"] == pytest.approx(0.8)
    again = CliRunner().invoke(main, ["stats", str(log), "--csv", str(csv)])
    assert again.exit_code == 1 and "exists (use --force" in again.output
    assert CliRunner().invoke(main, ["stats", str(log), "--csv", str(csv), "--force"]).exit_code == 0


def test_cli_two_logs_side_by_side(tmp_path):
    a = _write(tmp_path, "real.sonarlog", _log_text(_two_sonar_rows()))
    rows = [(k, 0, 0, 0, k % 2, 5000 if k % 4 == 1 else 1100) for k in range(8)]
    b = _write(tmp_path, "sim.sonarlog", _log_text(rows))
    csv = tmp_path / "cmp.csv"
    result = CliRunner().invoke(main, ["stats", str(a), str(b), "--csv", str(csv)])
    assert result.exit_code == 0, result.output
    table = pd.read_csv(csv, index_col="sonar")
    # sonar 1 of sim: readings 1, 3, 5, 7 -> 5000, 1100, 5000, 1100: no-echo 0.5 against 0.8
    assert table.loc[1, "no_echo_sim"] == pytest.approx(0.5)
    assert table.loc[1, "no_echo_diff"] == pytest.approx(-0.3)
    assert table.loc[0, "q50_mm_rel"] == pytest.approx(1100 / 2500 - 1)


def test_cli_world_incidence_and_png(tmp_path):
    _write(tmp_path, "wall.yaml", WORLD)
    rows = [(0, 0, 0, 0, 0, 2000), (0.5, 0, 0, 0, 1, 5000), (1, 0, 0, 0, 0, 2000), (1.5, 0, 0, 0, 1, 2310)]
    log = _write(tmp_path, "w.sonarlog", _log_text(rows, "# world: wall.yaml\n# start_pose: [0, 0, 0]\n"))
    csv, png = tmp_path / "w.csv", tmp_path / "w.png"
    result = CliRunner().invoke(main, ["stats", str(log), "--csv", str(csv), "--png", str(png)])
    assert result.exit_code == 0, result.output
    assert "incidence" in result.output
    inc = pd.read_csv(tmp_path / "w.incidence.csv", index_col="incidence_deg")
    assert inc.loc[30.0, "echo_share"] == pytest.approx(0.5)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    again = CliRunner().invoke(main, ["stats", str(log), "--png", str(png)])
    assert again.exit_code == 1 and "exists" in again.output


def test_cli_needs_a_start_pose_for_a_world(tmp_path):
    _write(tmp_path, "wall.yaml", WORLD)
    log = _write(tmp_path, "n.sonarlog", _log_text([(0, 0, 0, 0, 0, 2000)]))
    result = CliRunner().invoke(main, ["stats", str(log), "--world", str(tmp_path / "wall.yaml")])
    assert result.exit_code == 1 and "start_pose" in result.output
    ok = CliRunner().invoke(main, ["stats", str(log), "--world", str(tmp_path / "wall.yaml"),
                                   "--start-pose", "0,0,0"])
    assert ok.exit_code == 0, ok.output


@pytest.mark.parametrize("text, expected", [
    ("not a log\n", "header"),
    (HEADER + "t_s,x_mm,y_mm,th_deg,sonar,range_mm\n0,0,0,0,7,1000\n", "sonar 7 is not in the header"),
])
def test_cli_bad_file_is_one_line(tmp_path, text, expected):
    log = _write(tmp_path, "bad.sonarlog", text)
    result = CliRunner().invoke(main, ["stats", str(log)])
    assert result.exit_code == 1
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and expected in lines[0] and "bad.sonarlog" in lines[0]


def test_cli_missing_file(tmp_path):
    result = CliRunner().invoke(main, ["stats", str(tmp_path / "nope.sonarlog")])
    assert result.exit_code == 1 and "no such log file" in result.output


def test_set_aside_a_device_code():
    # sonar 0: 1000, 2465, 2465, 5000 -> with 2465 set aside: 2 readings, no-echo 0.5, set_aside 0.5
    rows = [(k, 0, 0, 0, 0, r) for k, r in enumerate([1000, 2465, 2465, 5000])]
    log = parse_log(_log_text(rows))
    t = st.sonar_stats(log, set_aside=(2465,))
    assert t.loc[0, "readings"] == 2 and t.loc[0, "no_echo"] == 0.5
    assert t.loc[0, "set_aside"] == 0.5 and t.loc[0, "q50_mm"] == 1000
    plain = st.sonar_stats(log)
    assert "set_aside" not in plain.columns and plain.loc[0, "mode_mm"] == 2465
    result = CliRunner().invoke(main, ["stats", "--help"])
    assert "--set-aside" in result.output


def test_cli_a_header_world_not_found_is_a_warning(tmp_path):
    log = _write(tmp_path, "m.sonarlog", _log_text([(0, 0, 0, 0, 0, 2000)], "# world: gone.yaml\n"
                                                   "# start_pose: [0, 0, 0]\n"))
    result = CliRunner().invoke(main, ["stats", str(log)])
    assert result.exit_code == 0, result.output
    assert "warning:" in result.output and "gone.yaml not found" in result.output
    assert "incidence_deg" not in result.output
    given = CliRunner().invoke(main, ["stats", str(log), "--world", str(tmp_path / "gone.yaml")])
    assert given.exit_code == 1 and "gone.yaml" in given.output
