"""write_atomically: a file is replaced whole or not at all."""

import pytest

from sonargrid_cli.atomic import write_atomically


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "out.bin"
    path.write_bytes(b"old")

    def torn(out):
        out.write(b"half of the new")
        raise KeyboardInterrupt  # Ctrl-C mid-write

    with pytest.raises(KeyboardInterrupt):
        write_atomically(path, torn)
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.bin"]


def test_a_write_replaces_the_file_at_exactly_its_path(tmp_path):
    path = tmp_path / "noext"
    assert write_atomically(path, lambda out: out.write(b"new")) == path
    assert path.read_bytes() == b"new" and [p.name for p in tmp_path.iterdir()] == ["noext"]
