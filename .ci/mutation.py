"""The mutation check of ``models/`` and ``fusion/``: do the tests notice a changed operator or constant?

    python .ci/mutation.py [--pass pure|kernels|both]      # by hand; not part of .ci/run

Runs mutmut 3 (``pip install 'mutmut>=3,<4'``) on a copy of HEAD (``git archive``: the checkout
is never touched) in two passes, and prints each pass's killed, surviving and untested mutants:

- ``pure``: the modules without compiled code (the registries, the model base, the rules'
  options, Bayes' build and read-out), against the default test suite, compiled as usual;
- ``kernels``: the models' reading and cell functions and the rules' cell updates, which are
  numba code: mutmut's trampolines cannot be compiled, so this pass runs uncompiled
  (``NUMBA_DISABLE_JIT=1``) against the tests that hold under plain Python (the models, the
  uncompiled kernels, the fusion rules). The table walk and ``models/evaluate.py`` rebuild
  kernels from their own source, which a trampoline replaces: they are left out.

The score is killed / (killed + survived): a mutant no selected test runs is "untested".
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tarfile
import tempfile
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PASSES = {
    "pure": dict(
        files=["models/registry.py", "models/base.py", "fusion/rules.py", "fusion/options.py", "fusion/bayes.py"],
        tests=["tests/"], env={}),
    "kernels": dict(
        files=["models/proposed.py", "models/standard.py", "models/elfes.py", "models/ros.py", "models/mrpt.py",
               "fusion/bayes_kernels.py", "fusion/himm.py", "fusion/dempster.py", "fusion/ros_layer.py"],
        tests=["tests/test_models.py", "tests/test_kernels_uncompiled.py", "tests/test_fusion_rules.py",
               "tests/test_fusion.py"],
        env={"NUMBA_DISABLE_JIT": "1"}),
}


def _toml_list(items) -> str:
    return "[" + ", ".join(f'"{i}"' for i in items) + "]"


def copy_of_head(target: Path) -> None:
    """HEAD's tracked files in ``target`` (nothing uncommitted, no run outputs)."""
    archive = target.with_suffix(".tar")
    subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", "-o", str(archive), "HEAD"], check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(target, filter="data")
    archive.unlink()


def run_pass(name: str, work: Path) -> Counter:
    spec = PASSES[name]
    tree = work / name
    copy_of_head(tree)
    with open(tree / "pyproject.toml", "a") as config:
        config.write("\n[tool.mutmut]\n"
                     f"source_paths = {_toml_list('sonargrid_cli/' + f for f in spec['files'])}\n"
                     f"pytest_add_cli_args_test_selection = {_toml_list(spec['tests'])}\n"
                     'also_copy = ["sonargrid_cli", "configs", "docs", "tests", "benchmarks"]\n')
    env = {**os.environ, **spec["env"]}
    subprocess.run([sys.executable, "-m", "mutmut", "run"], cwd=tree, env=env, check=True,
                   stdout=subprocess.DEVNULL)
    listing = subprocess.run([sys.executable, "-m", "mutmut", "results", "--all", "true"], cwd=tree, env=env,
                             check=True, capture_output=True, text=True).stdout
    return Counter(line.rsplit(": ", 1)[1].strip() for line in listing.splitlines() if ": " in line)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pass", dest="which", choices=[*PASSES, "both"], default="both")
    args = parser.parse_args()
    names = list(PASSES) if args.which == "both" else [args.which]
    with tempfile.TemporaryDirectory(prefix="sonargrid-mutation-") as work:
        for name in names:
            counts = run_pass(name, Path(work))
            killed, survived = counts["killed"], counts["survived"]
            score = killed / (killed + survived) if killed + survived else float("nan")
            others = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()) if k not in ("killed", "survived"))
            print(f"{name}: {killed} killed, {survived} survived ({others or 'no others'}): score {score:.0%}")


if __name__ == "__main__":
    main()
