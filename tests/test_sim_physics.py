"""The validation figures of sonar-physics.md section 5, against hand-computed geometry.

Each test builds a tiny world whose true echo distances are known on paper, fires
enough pings for the rates to be meaningful (binomial 3-sigma well inside the
bounds), and checks the spec's figures.
"""

import math

import numpy as np
import pytest

from sonargrid_cli.logs.robots import load_robot
from sonargrid_cli.resources import CONFIGS_DIR
from sonargrid_cli.sim.beam import beam_table
from sonargrid_cli.sim.sonar import build_scene, fire, fire_batch
from sonargrid_cli.formats.sonar_params import SonarParams, params_with
from sonargrid_cli.formats.world import load_world, world_from_dict

CLEAN = SonarParams(p_outlier=0.0)  # outliers are tested on their own
SMOOTH = {"roughness_mm": 0.2}


def scene(*walls, material=SMOOTH):
    return build_scene(world_from_dict({"walls": [{"points": [list(p) for p in w], "material": material}
                                                  for w in walls]}))


def pings(sc, xy, heading_deg, n, params=CLEAN, seed=0):
    xy = np.broadcast_to(np.asarray(xy, float), (n, 2))
    return fire_batch(xy, np.full(n, math.radians(heading_deg)), sc, params, np.random.default_rng(seed))


def detected(readings, true_m, below=0.02, above=0.07):
    """A reading of the echo at ``true_m``: threshold-crossing bias only adds (<= 5.6 cm)."""
    return ((readings >= (true_m - below) * 1e3) & (readings <= (true_m + above) * 1e3)).mean()


# A long wall x = d, seen from the origin: the perpendicular foot is (d, 0) whatever the heading.
def wall_at(d):
    return scene([(d, -10), (d, 10)])


def test_beam_half_angles_match_the_computed_piston_pattern():
    ideal = beam_table(bandwidth_frac=0.0)
    theta = np.deg2rad(np.arange(0, 20, 0.01))
    one_way = ideal.one_way_db(theta)
    first_below = lambda level, limit: np.degrees(theta[np.argmax(level < limit)])
    assert first_below(one_way, -3) == pytest.approx(5.3, abs=0.1)
    assert first_below(one_way, -6) == pytest.approx(7.3, abs=0.1)
    assert first_below(2 * one_way, -3) == pytest.approx(3.8, abs=0.1)
    # ka = 17.4: first null at asin(3.8317 / 17.4) = 12.7 deg, first sidelobe -17.6 dB one way
    assert np.degrees(theta[np.argmin(one_way[theta < np.deg2rad(15)])]) == pytest.approx(12.7, abs=0.1)
    assert 2 * ideal.one_way_db(np.deg2rad(17.2)) == pytest.approx(-35.2, abs=0.5)
    # the frequency average fills the null but leaves the main lobe alone
    averaged = beam_table()
    assert averaged.one_way_db(np.deg2rad(12.7)) > ideal.one_way_db(np.deg2rad(12.7)) + 10
    assert averaged.one_way_db(np.deg2rad(5.3)) == pytest.approx(-3, abs=0.1)


def test_1_head_on_plane_at_1m_reads_1m():
    r = pings(wall_at(1.0), (0, 0), 0, 2000)
    assert abs(r.mean() - 1000) <= 5
    assert r.std() <= 5
    assert np.all(r == np.round(r))


def test_1_no_echo_reads_exactly_max_range_and_nothing_reads_below_r_min():
    behind = pings(wall_at(1.0), (0, 0), 180, 500)
    too_far = pings(wall_at(6.0), (0, 0), 0, 500)
    assert np.all(behind == 5000.0) and np.all(too_far == 5000.0)
    # a wall 10 cm away is inside r_min: skipped, and nothing else echoes
    close = pings(wall_at(0.10), (0, 0), 0, 500)
    assert np.all(close == 5000.0)
    # with outliers on, readings stay within [r_min, r_max]
    noisy = pings(wall_at(0.10), (0, 0), 0, 4000, SonarParams())
    assert noisy.min() >= 150 and noisy.max() == 5000


def test_outliers_are_rare_and_uniform():
    r = pings(wall_at(6.0), (0, 0), 0, 40000, SonarParams())
    wild = r[r < 5000]
    assert 0.0035 <= len(wild) / len(r) <= 0.0065  # p = 0.005, 3 sigma = 0.001
    assert 150 <= wild.min() and wild.max() <= 5000 and abs(np.median(wild) - 2575) < 400


@pytest.mark.parametrize("distance", [0.5, 1.5, 2.5, 3.5, 4.5])
def test_2_smooth_plane_seen_near_the_normal_and_lost_beyond_the_critical_angle(distance):
    sc = wall_at(distance)
    for beta in (0, 4, 8):
        assert detected(pings(sc, (0, 0), beta, 300), distance) >= 0.95, beta
    for beta in (12, 25, 30, 35, 40):
        assert (pings(sc, (0, 0), beta, 300) < 5000).mean() <= 0.05, beta


def test_2_a_more_sensitive_receiver_hears_the_third_sidelobe_close_by():
    loud = params_with({"m0_db": 60.0}, CLEAN)
    for distance in (0.5, 1.0):
        assert detected(pings(wall_at(distance), (0, 0), 42, 300, loud), distance) >= 0.5
        assert (pings(wall_at(distance), (0, 0), 42, 300) < 5000).mean() <= 0.05


def test_3_region_of_constant_depth_spans_9_to_11_degrees():
    sc = wall_at(1.0)
    angles = np.arange(0, 16, 0.5)
    flat = [abs(np.median(pings(sc, (0, 0), a, 200)) - 1000) <= 10 for a in angles]
    half_width = angles[np.argmin(flat)] - 0.5  # last angle of the unbroken run from 0
    assert all(flat[: np.argmin(flat)])
    assert 9.0 <= half_width <= 11.0
    # and symmetric
    assert abs(np.median(pings(sc, (0, 0), -half_width, 200)) - 1000) <= 10


@pytest.mark.parametrize("distance", [1.0, 3.0])
def test_4_corner_returns_the_vertex_distance_over_its_whole_aperture(distance):
    sc = scene([(10, 0), (0, 0), (0, 10)])  # concave right-angle corner at the origin
    # Range noise is sigma = hypot(2 mm, 0.2 % r) (6.3 mm at 3 m), so the spec's +-1 cm
    # holds at 1 m; at 3 m take 3 sigma. Aimed at the vertex from |gamma| > 34 deg, the
    # beam is within 11 deg of the other wall's normal, whose foot at d cos(45 - |gamma|)
    # may echo first (11 mm short at 40 deg, 3 m): that is a reading of the corner too.
    tol = max(10.0, 3 * math.hypot(2.0, 2.0 * distance))
    for gamma in [-44, -40, -30, -15, 0, 15, 30, 40, 44]:
        phi = math.radians(45 + gamma)
        xy = (distance * math.cos(phi), distance * math.sin(phi))
        aim = math.degrees(phi) + 180  # straight at the vertex
        r = pings(sc, xy, aim, 200)
        lo = 1000 * distance * min(1.0, math.cos(math.radians(45 - abs(gamma)))) - tol
        assert ((r >= lo) & (r <= distance * 1000 + tol)).mean() >= 0.95, gamma


@pytest.mark.parametrize("beta", [25, 30, 40, 45, 60])
def test_4_lone_plane_aimed_obliquely_at_the_same_point_gives_nothing(beta):
    sc = scene([(-10, 0), (10, 0)])  # the corner's floor wall alone, extended
    for distance in (1.0, 3.0):
        phi = math.radians(90 - beta)  # axis at beta from the wall normal
        xy = (distance * math.cos(phi), distance * math.sin(phi))
        r = pings(sc, xy, math.degrees(phi) + 180, 200)
        assert (r < 5000).mean() <= 0.05


def test_5_edge_seen_end_on_is_weak():
    sc = scene([(0, 0), (10, 0)])  # seen end-on from -x: no plane foot, only the end
    near = pings(sc, (-1.5, 0), 0, 1000)
    far = pings(sc, (-3.0, 0), 0, 1000)
    assert detected(near, 1.5) >= 0.9
    assert detected(far, 3.0) <= 0.5
    assert detected(far, 3.0) >= 0.05  # weak, not absent


def _ring_pings(n_poses, seed):
    sc = build_scene(load_world(CONFIGS_DIR / "worlds" / "empty-4x4.yaml"))
    mounts = np.asarray(load_robot("amigo-sh").sonars)
    rng = np.random.default_rng(seed)
    centre = rng.uniform(0.4, 3.6, (n_poses, 2))
    th = rng.uniform(-np.pi, np.pi, n_poses)[:, None]
    mx, my = mounts[:, 0] / 1e3, mounts[:, 1] / 1e3
    S = np.stack([centre[:, :1] + np.cos(th) * mx - np.sin(th) * my,
                  centre[:, 1:] + np.sin(th) * mx + np.cos(th) * my], axis=-1).reshape(-1, 2)
    H = (th + np.radians(mounts[:, 2])).reshape(-1)
    return S, H, fire_batch(S, H, sc, CLEAN, rng)


def _box_distance(S, H, size=4.0):
    """Distance along each axis ray to the wall of the box [0, size]^2."""
    d = np.stack([np.cos(H), np.sin(H)], axis=1)
    out = np.full(len(S), np.inf)
    for k in (0, 1):
        for wall in (0.0, size):
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (wall - S[:, k]) / d[:, k]
            out = np.where((t > 0) & (t < out), t, out)
    return out


def test_6_empty_room_ring_statistics():
    S, H, r = _ring_pings(600, seed=6)
    echo = r < 5000
    assert 0.35 <= 1 - echo.mean() <= 0.55
    beyond = echo & (r > _box_distance(S, H) * 1000 + 100)
    assert 0.25 <= beyond.sum() / echo.sum() <= 0.40

    # one-bounce wall images of the corners: S mirrored in a wall, to a corner off that wall
    corners = np.array([(0, 0), (4, 0), (4, 4), (0, 4)], float)
    images = []
    for axis, line in ((0, 0.0), (0, 4.0), (1, 0.0), (1, 4.0)):
        img = S.copy()
        img[:, axis] = 2 * line - S[:, axis]
        for V in corners[corners[:, axis] != line]:
            images.append(np.hypot(*(img - V).T))
    images = np.array(images) * 1000
    direct = [np.abs(S[:, 0]), np.abs(S[:, 1]), 4 - S[:, 0], 4 - S[:, 1]]  # plane feet
    direct += [np.hypot(*(S - V).T) for V in corners]
    direct = np.array(direct) * 1000
    near = lambda table: (np.abs(r[None] - table - 20) <= 40).any(axis=0)  # bias adds 0-56 mm
    via_image = echo & near(images) & ~near(direct)
    assert via_image.mean() >= 0.01


def test_fire_one_reading_matches_the_geometry():
    world = world_from_dict({"walls": [{"from": [2, -5], "to": [2, 5]}]})
    r = fire((0.5, 0.0), 0.0, world, CLEAN, np.random.default_rng(1))
    assert abs(r - 1500) <= 10
