"""A plain install works: the wheel ships the bundled configs and logs, and names find them.

The wheel is built from a copy of the checkout and unpacked to a directory put
first on ``PYTHONPATH``, which is what a wheel install amounts to; the commands then
run from an empty directory, so nothing can come from the checkout's ``configs/``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from sonargrid_cli import resources
from sonargrid_cli.errors import InputError
from sonargrid_cli.resources import CONFIGS_DIR, PAPER_RUN_DIR, find_config
from sonargrid_cli.sweep import load_config

from .conftest import one_line_error, run_cli

ROOT = Path(__file__).resolve().parents[1]
NOT_SOURCE = shutil.ignore_patterns(".git", ".venv", "build", "dist", "runs", "*.egg-info",
                                    "__pycache__", "*.pyc", ".hypothesis", ".pytest_cache")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel of a clean copy of the checkout (an in-tree build/ could leave stale files)."""
    tmp = tmp_path_factory.mktemp("wheel")
    source = tmp / "source"
    shutil.copytree(ROOT, source, ignore=NOT_SOURCE)
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(source), "--no-deps", "-q",
                    "-w", str(tmp / "dist")], check=True, capture_output=True)
    (built,) = (tmp / "dist").glob("sonargrid-*.whl")
    return built


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> Path:
    """The wheel unpacked, as pip would lay it out in site-packages."""
    site = tmp_path_factory.mktemp("site")
    with zipfile.ZipFile(wheel) as archive:
        archive.extractall(site)
    return site


def _source_files(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")
            if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"}


@pytest.mark.slow
def test_wheel_ships_every_config_robot_world_drive_and_bundled_log(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = {n.removeprefix("sonargrid_cli/configs/") for n in names if n.startswith("sonargrid_cli/configs/")}
    assert shipped == _source_files(ROOT / "configs")
    for must in ("paper.yaml", "smoke.yaml", "standard.yaml", "robots/amigo-sh.yaml", "robots/amigo.yaml",
                 "robots/p3dx.yaml", "worlds/paper-room.yaml", "drives/uturn.yaml",
                 "data/paper-room/run-1.sonarlog", "data/paper-room/run-2.sonarlog",
                 "data/paper-room/world.yaml", "data/paper-room/truth.npy"):
        assert must in shipped, must
    # one top-level package, nothing in site-packages beside it
    assert {n.split("/")[0] for n in names} == {"sonargrid_cli", "sonargrid-0.1.0.dist-info"}


@pytest.mark.slow
def test_wheel_ships_every_subpackage(wheel):
    """pyproject.toml lists the packages: a subpackage missing from that list is missing here."""
    names = set(zipfile.ZipFile(wheel).namelist())
    for init in (ROOT / "sonargrid_cli").rglob("__init__.py"):
        name = init.relative_to(ROOT).as_posix()
        assert name in names, f"{init.parent.relative_to(ROOT)} is not in pyproject.toml's packages"


def _installed_run(site: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(site)}
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=120)


@pytest.mark.slow
def test_installed_wheel_finds_its_configs_from_an_empty_directory(installed, tmp_path):
    probe = (
        "from sonargrid_cli import resources as r\n"
        "from sonargrid_cli.logs import load_robot\n"
        "print(r.CONFIGS_DIR)\n"
        "print(r.PAPER_RUN_DIR / 'run-1.sonarlog')\n"
        "print(r.find_config('smoke', 'config'))\n"
        "print(r.find_config('empty-4x4', 'world'))\n"
        "print(load_robot('amigo-sh').name)\n"
    )
    probed = _installed_run(installed, tmp_path, "-c", probe)
    assert probed.returncode == 0, probed.stderr
    configs, run_1, smoke, world, robot = probed.stdout.splitlines()
    package = installed / "sonargrid_cli" / "configs"
    assert Path(configs) == package
    assert Path(run_1) == package / "data" / "paper-room" / "run-1.sonarlog" and Path(run_1).is_file()
    assert Path(smoke) == package / "smoke.yaml"
    assert Path(world) == package / "worlds" / "empty-4x4.yaml"
    assert robot == "amigo-sh"

    swept = _installed_run(installed, tmp_path, "-m", "sonargrid_cli", "sweep", "--dry-run")
    assert swept.returncode == 0, swept.stderr
    assert swept.stdout.splitlines()[0].startswith(f"{package / 'paper.yaml'}: proposed model")
    assert swept.stdout.splitlines()[-1] == "points: 1440"
    assert list(tmp_path.iterdir()) == []  # a dry run writes nothing, here or elsewhere


# --- name and path lookup, from a directory that is not the checkout ---------------------------

@pytest.mark.parametrize("name, kind, expected", [
    ("paper", "config", "paper.yaml"),
    ("smoke.yaml", "config", "smoke.yaml"),
    ("paper-room", "world", "worlds/paper-room.yaml"),
    ("empty-4x4.yaml", "world", "worlds/empty-4x4.yaml"),
    ("uturn", "drive", "drives/uturn.yaml"),
])
def test_a_bare_name_finds_the_bundled_file(name, kind, expected, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert find_config(name, kind) == CONFIGS_DIR / expected


def test_a_users_file_is_found_by_path_first(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "smoke.yaml").write_text("name: mine\n")
    (tmp_path / "configs").mkdir()
    (tmp_path / "configs" / "paper.yaml").write_text("name: mine\n")
    assert find_config("smoke.yaml", "config") == Path("smoke.yaml")
    assert find_config("configs/paper.yaml", "config") == Path("configs/paper.yaml")
    assert find_config(tmp_path / "smoke.yaml", "config") == tmp_path / "smoke.yaml"
    assert find_config("smoke", "config") == CONFIGS_DIR / "smoke.yaml"  # a name is a name


@pytest.mark.parametrize("given", ["configs/paper.yaml", "./paper.yaml", "elsewhere/uturn"])
def test_a_missing_path_with_a_directory_is_never_swapped_for_a_bundled_file(given, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert find_config(given, "config") == Path(given)


def test_an_unknown_name_lists_the_bundled_ones(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError) as info:
        find_config("paper-rom", "world")
    worlds = sorted(p.stem for p in (CONFIGS_DIR / "worlds").glob("*.yaml"))
    assert "paper-room" in worlds and len(worlds) >= 6
    assert str(info.value) == ("paper-rom: no such file, nor a bundled world of that name "
                               f"(bundled: {', '.join(worlds)})")
    assert resources.bundled("drive") == sorted(p.stem for p in (CONFIGS_DIR / "drives").glob("*.yaml"))


def test_bundled_sweep_configs_read_the_bundled_logs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("paper", "smoke", "standard"):
        cfg = load_config(find_config(name, "config"))
        assert cfg.logs.a == PAPER_RUN_DIR / "run-1.sonarlog"
        assert cfg.logs.b == PAPER_RUN_DIR / "run-2.sonarlog"
        assert cfg.truth == PAPER_RUN_DIR / "world.yaml"


def test_sweep_takes_a_bundled_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = run_cli("sweep", "smoke", "--dry-run")
    assert result.exit_code == 0, result.output
    assert result.stdout.splitlines()[-1] == "points: 32"  # 2 x 2 x 2 x 4


def test_unknown_names_are_one_line_errors(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    one_line_error(run_cli("sweep", "smok", "--dry-run"), "smok", "paper, peers, rosmap-truth, smoke, standard")
    one_line_error(run_cli("simulate", "nowhere", "--out", tmp_path / "out"), "nowhere", "paper-room")
    one_line_error(run_cli("simulate", "--drive", "u-turn", "--out", tmp_path / "out"), "u-turn", "uturn")
    one_line_error(run_cli("sim-robot", "--tcp", "127.0.0.1:0", "--world", "nowhere"), "nowhere", "paper-room")
    assert not (tmp_path / "out").exists()
