"""What a sweep's worker process imports: its task's module and no drawing library."""

import subprocess
import sys


def test_a_sweep_worker_imports_no_matplotlib():
    """A worker unpickles tasks of ``sweep.evaluate`` (and keeps thumbnails); importing matplotlib
    there cost each dask or loky worker process about a second of CPU per sweep."""
    code = ("import sys\n"
            "import sonargrid_cli.sweep.evaluate, sonargrid_cli.render.thumbnails\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib'))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
