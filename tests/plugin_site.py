"""A package installed for a test as pip would leave it: a module and a dist-info with entry points,
in a directory the commands get on PYTHONPATH (``test_model_plugins``, ``test_fusion_plugins``)."""

import shutil
import subprocess
import sys
from pathlib import Path


def install(site: Path, source: Path, module: str, group: str, name: str, value: str) -> Path:
    """``source`` copied to ``site/module.py``, declared as ``name = value`` under entry-point ``group``."""
    site.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source, site / f"{module}.py")
    info = site / f"{module}-0.1.dist-info"
    info.mkdir(exist_ok=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {module.replace('_', '-')}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[{group}]\n{name} = {value}\n")
    return site


def run(site: Path, cwd: Path, *args) -> subprocess.CompletedProcess:
    """``sonargrid ARGS`` in a process that sees ``site`` (and nothing else of the test's environment)."""
    env = {"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin", "HOME": str(Path.home())}
    return subprocess.run([sys.executable, "-m", "sonargrid_cli", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)
