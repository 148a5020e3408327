"""A study's ``materials:``: calibrated materials replace the worlds' materials of the same names."""

from __future__ import annotations

import pytest

from sonargrid_cli.errors import InputError
from sonargrid_cli.resources import CONFIGS_DIR
from sonargrid_cli.formats.world import MATERIALS, load_world, world_from_dict
from sonargrid_cli.study import load_study
from sonargrid_cli.study.runner import _digest, _write_world, world_data


def _study(tmp_path, materials: str = ""):
    path = tmp_path / "s.yaml"
    path.write_text(f"name: s\nworlds:\n  - {{world: {CONFIGS_DIR / 'worlds/corridor.yaml'}, "
                    f"drive: {CONFIGS_DIR / 'drives/corridor.yaml'}}}\nsweep: {CONFIGS_DIR / 'smoke.yaml'}\n"
                    + materials)
    return path


def test_study_materials_replace_the_worlds(tmp_path):
    config = load_study(_study(tmp_path, "materials:\n  block: {roughness_mm: 1.0, diffuse_db: -12}\n"))
    assert config.materials == {"block": {"roughness_mm": 1.0, "diffuse_db": -12}}
    world = world_from_dict(world_data(config.worlds[0][1], config.materials))
    original = load_world(CONFIGS_DIR / "worlds/corridor.yaml")
    assert [(w.start, w.end) for w in world.walls] == [(w.start, w.end) for w in original.walls]
    block = [w for w in original.walls if w.material == MATERIALS["block"]]
    assert block  # the corridor's south wall is block
    for new, old in zip(world.walls, original.walls):
        if old.material == MATERIALS["block"]:
            assert new.material.diffuse_db == -12 and new.material.roughness_mm == 1.0
        else:
            assert new.material == old.material
    # the case's world.yaml carries them, so what a log's header names is what was simulated
    target = tmp_path / "world.yaml"
    _write_world(config.worlds[0][1], config.materials, target)
    assert load_world(target).walls == world.walls
    # and the study's digest changes with them (a calibrated study never reuses a plain one's runs)
    plain = load_study(_study(tmp_path))
    assert plain.materials == {} and _digest(plain) != _digest(config)


def test_study_materials_errors_name_the_study_file(tmp_path):
    path = _study(tmp_path, "materials:\n  block: {diffuse: -12}\n")
    with pytest.raises(InputError, match=r"s.yaml:6: materials.block.diffuse: unknown material key"):
        load_study(path)
    path = _study(tmp_path, "materials: [block]\n")
    with pytest.raises(InputError, match=r"s.yaml:5: materials: must be a mapping"):
        load_study(path)


def test_the_calibrated_study_config_loads():
    config = load_study(CONFIGS_DIR / "study-calibrated.yaml")
    plain = load_study(CONFIGS_DIR / "study.yaml")
    assert [w[0] for w in config.worlds] == [w[0] for w in plain.worlds]
    assert config.seeds == plain.seeds and config.sweep == plain.sweep
    assert config.materials  # every named material it replaces is one the worlds may use
    assert set(config.materials) <= set(MATERIALS)


def test_the_calibrated_materials_are_the_fitted_real_wall():
    """study-calibrated.yaml's materials are corridor-real.yaml's fitted real-wall (kept in step)."""
    import yaml

    world = yaml.safe_load((CONFIGS_DIR / "worlds" / "corridor-real.yaml").read_text())
    fitted = world["materials"]["real-wall"]
    config = load_study(CONFIGS_DIR / "study-calibrated.yaml")
    for name, material in config.materials.items():
        assert material == fitted, name


def test_the_runner_simulates_with_the_study_materials(tmp_path):
    from sonargrid_cli.logs import load_robot, read_log
    from sonargrid_cli.study.config import StudyCase
    from sonargrid_cli.study.runner import simulate_cases

    drive = tmp_path / "short.yaml"
    drive.write_text("start_pose: [1.0, 1.0, 0.0]\nsegments:\n  - {forward_mm: 400, speed_mm_s: 200}\n")
    case = StudyCase("corridor", CONFIGS_DIR / "worlds" / "corridor.yaml", drive, 1)
    materials = {"paint": {"diffuse_db": -10.0}, "block": {"diffuse_db": -10.0}}
    simulate_cases([case], tmp_path / "plain", load_robot("p3dx"), 1, echo=lambda *a: None)
    simulate_cases([case], tmp_path / "cal", load_robot("p3dx"), 1, echo=lambda *a: None, materials=materials)
    plain_dir, cal_dir = (tmp_path / d / "corridor" / "seed-1" for d in ("plain", "cal"))
    assert (plain_dir / "world.yaml").read_bytes() == (CONFIGS_DIR / "worlds" / "corridor.yaml").read_bytes()
    cal_world, original = load_world(cal_dir / "world.yaml"), load_world(CONFIGS_DIR / "worlds" / "corridor.yaml")
    for new, old in zip(cal_world.walls, original.walls):
        if old.material in (MATERIALS["paint"], MATERIALS["block"]):
            # a material given replaces the whole material: keys not given take the defaults
            assert new.material == MATERIALS["paint"].__class__(diffuse_db=-10.0)
        else:
            assert new.material == old.material
    plain_log, cal_log = read_log(plain_dir / "run-1.sonarlog"), read_log(cal_dir / "run-1.sonarlog")
    assert len(plain_log) == len(cal_log)
    # the same seed, other walls: the oblique sonars hear more with diffuse scattering
    assert (cal_log.frame["range_mm"] < 5000).sum() > (plain_log.frame["range_mm"] < 5000).sum()
