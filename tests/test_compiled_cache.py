"""The compiled-kernel cache and a run's fingerprint are keyed on every compiled source, found by scanning."""

import os
import shutil
import subprocess
import sys

import pytest

from sonargrid_cli import compiled_cache


def _copy_package(tmp_path, monkeypatch):
    copy = tmp_path / "pkg"
    shutil.copytree(compiled_cache.PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(compiled_cache, "PACKAGE_DIR", copy)
    return copy


def test_the_scan_finds_every_numba_module_without_a_list():
    found = {str(p) for p in compiled_cache.compiled_sources()}
    assert {"fusion/bayes_kernels.py", "models/evaluate.py", "models/proposed.py", "models/standard.py", "models/elfes.py",
            "models/ros.py", "models/mrpt.py", "fusion/dempster.py", "fusion/himm.py"} <= found
    assert "sweep/config.py" not in found and "mapping.py" not in found and "fusion/bayes.py" not in found


def test_editing_any_compiled_source_moves_the_cache(tmp_path, monkeypatch):
    copy = _copy_package(tmp_path, monkeypatch)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    before = compiled_cache.cache_dir()
    assert before.parent == tmp_path / "cache" / "sonargrid"
    for name in ("models/ros.py", "fusion/himm.py"):  # not the kernel's own file
        previous = compiled_cache.cache_dir()
        with open(copy / name, "a") as f:
            f.write("\n# a changed formula\n")
        assert compiled_cache.cache_dir() != previous


def test_a_new_compiled_module_is_keyed_on(tmp_path, monkeypatch):
    copy = _copy_package(tmp_path, monkeypatch)
    before = compiled_cache.sources_digest()
    (copy / "models" / "toy.py").write_text("from numba import njit\n")
    assert compiled_cache.sources_digest() != before
    (copy / "notes.py").write_text("x = 1\n")  # not compiled: no effect
    after = compiled_cache.sources_digest()
    (copy / "notes.py").write_text("x = 2\n")
    assert compiled_cache.sources_digest() == after


def test_the_running_package_uses_it_unless_the_user_chose(monkeypatch):
    import numba

    assert bool(numba.config.CACHE_DIR) or numba.config.DISABLE_JIT  # configured at import when compiling
    monkeypatch.setenv("NUMBA_CACHE_DIR", "/somewhere/else")
    monkeypatch.setattr(numba.config, "CACHE_DIR", "/somewhere/else")
    compiled_cache.configure()
    assert numba.config.CACHE_DIR == "/somewhere/else"


def test_an_uncompiled_run_makes_no_cache_directory(tmp_path, monkeypatch):
    import numba

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(numba.config, "DISABLE_JIT", True)
    monkeypatch.setattr(numba.config, "CACHE_DIR", "")
    compiled_cache.configure()
    assert numba.config.CACHE_DIR == ""
    assert not (tmp_path / "cache").exists()


def test_vector_features_lift_the_256_bit_preference_only_where_there_is_avx512():
    assert compiled_cache.vector_features("+sse2,+avx2,-avx512f,+fma") is None
    lifted = compiled_cache.vector_features("+sse2,+avx2,+avx512f,+prefer-256-bit,+fma")
    assert lifted.split(",") == ["+sse2", "+avx2", "+avx512f", "+fma", "-prefer-256-bit"]
    assert compiled_cache.vector_features(lifted) == lifted  # idempotent: a worker re-reading it


@pytest.mark.parametrize("users", [None, "+sse2"])
def test_the_features_are_lifted_unless_the_user_chose_them(tmp_path, monkeypatch, users):
    import numba
    import numba.core.codegen

    if numba.config.DISABLE_JIT:
        pytest.skip("uncompiled: nothing is compiled, so configure() leaves the CPU alone")

    monkeypatch.setattr(numba.core.codegen, "get_host_cpu_features", lambda: "+avx2,+avx512f")  # a faked host
    monkeypatch.setattr(numba.config, "CPU_FEATURES", users)
    _isolate_environment(monkeypatch, tmp_path, users)
    compiled_cache.configure()
    expected = "+avx2,+avx512f,-prefer-256-bit" if users is None else users
    assert numba.config.CPU_FEATURES == expected and os.environ["NUMBA_CPU_FEATURES"] == expected


def _isolate_environment(monkeypatch, tmp_path, features):
    """A copy of the environment for configure() to write into: what it writes about a faked host
    must not reach later tests' worker processes (they would compile for a CPU this is not)."""
    monkeypatch.setattr(os, "environ", os.environ.copy())
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("NUMBA_CPU_NAME", raising=False)
    if features is None:
        monkeypatch.delenv("NUMBA_CPU_FEATURES", raising=False)
    else:
        monkeypatch.setenv("NUMBA_CPU_FEATURES", features)


def test_a_faked_host_leaves_the_real_environment_as_it_was(tmp_path, monkeypatch):
    import numba
    import numba.core.codegen

    if numba.config.DISABLE_JIT:
        pytest.skip("uncompiled: configure() leaves the CPU alone")
    before = os.environ.get("NUMBA_CPU_FEATURES")
    with monkeypatch.context() as patch:
        patch.setattr(numba.core.codegen, "get_host_cpu_features", lambda: "+avx2,+avx512f")
        patch.setattr(numba.config, "CPU_FEATURES", None)
        _isolate_environment(patch, tmp_path, None)
        compiled_cache.configure()
        assert os.environ["NUMBA_CPU_FEATURES"].startswith("+avx2,+avx512f")
    assert os.environ.get("NUMBA_CPU_FEATURES") == before


def test_unsupported_features_are_those_the_host_turns_off():
    host = "+sse2,+avx2,-avx512f,-avx512bw,+fma"
    assert compiled_cache.unsupported_features("+avx2,+avx512f,-prefer-256-bit", host) == ("+avx512f",)
    assert compiled_cache.unsupported_features("+avx2,-avx512f", host) == ()  # turning one off is always safe
    assert compiled_cache.unsupported_features("+sse4.2", host) == ()  # not named by the host: LLVM's call
    assert compiled_cache.unsupported_features("+avx512bw,+avx512f", host) == ("+avx512bw", "+avx512f")


@pytest.mark.parametrize("host", ["+avx2,-avx512f,+fma", "+avx2,+avx512f"])
def test_features_the_host_lacks_are_never_asked_for(tmp_path, monkeypatch, host):
    """A NUMBA_CPU_FEATURES naming AVX-512 (carried over from another machine, or leaked by a test)
    on a host without it is replaced by the host's own features, with a warning."""
    import numba
    import numba.core.codegen

    if numba.config.DISABLE_JIT:
        pytest.skip("uncompiled: configure() leaves the CPU alone")
    monkeypatch.setattr(numba.core.codegen, "get_host_cpu_features", lambda: host)
    monkeypatch.setattr(numba.config, "CPU_FEATURES", "+avx2,+avx512f,-prefer-256-bit")
    _isolate_environment(monkeypatch, tmp_path, "+avx2,+avx512f,-prefer-256-bit")
    if "-avx512f" in host:
        with pytest.warns(RuntimeWarning, match=r"\+avx512f, which this CPU lacks"):
            compiled_cache.configure()
        assert numba.config.CPU_FEATURES is None and "NUMBA_CPU_FEATURES" not in os.environ
    else:  # the host has it: the user's choice stands
        compiled_cache.configure()
        assert numba.config.CPU_FEATURES == "+avx2,+avx512f,-prefer-256-bit"


def test_warm_marks_are_per_name_in_the_cache_directory(tmp_path, monkeypatch):
    import numba

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    assert not compiled_cache.is_warm(["measures"])
    compiled_cache.mark_warm(["measures"])
    assert compiled_cache.is_warm(["measures"]) and not compiled_cache.is_warm(["measures", "batched-ros"])
    monkeypatch.setattr(numba.config, "CPU_FEATURES", "+sse2")  # another target: its code is not there yet
    assert not compiled_cache.is_warm(["measures"])
    monkeypatch.undo()
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(numba.config, "CACHE_DIR", "")  # no cache directory: never warm, nothing written
    compiled_cache.mark_warm(["measures"])
    assert not compiled_cache.is_warm(["measures"])


def test_the_package_imports_numba_only_when_used_and_configures_it_then(tmp_path):
    """``import sonargrid_cli`` leaves numba out (``sonargrid --help`` need not load it); the first
    import of numba, by whoever, points its cache at the package's directory."""
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT")}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    code = ("import sys, sonargrid_cli\n"
            "from sonargrid_cli import compiled_cache\n"
            "assert 'numba' not in sys.modules, 'numba imported with the package'\n"
            "import numba\n"
            "print(numba.config.CACHE_DIR == str(compiled_cache.cache_dir()), numba.__loader__.__class__.__name__)\n")
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True", "SourceFileLoader"]
