"""The report's model figures, kept once per installation (``report.figure_cache``): a kept figure
is the freshly drawn one to the byte, a torn or altered entry is drawn again, the key follows every
input, and a cache that cannot be written only means drawing."""

import dataclasses
import os

import pytest

from sonargrid_cli.report import figure_cache, figures_models
from sonargrid_cli.report.drawing import Drawer


@pytest.fixture
def cache(tmp_path, monkeypatch):
    directory = tmp_path / "cache"
    monkeypatch.setenv(figure_cache.ENV_VAR, str(directory))
    return directory


def _write(figure, path) -> bool:
    """``figure`` to ``path`` as the report writes it (drawn in this process); True when copied."""
    return figure_cache.copy_or_draw(figure, path, Drawer(workers=0).draw)


@pytest.mark.parametrize("figure", figures_models.MODEL_FIGURES, ids=lambda f: f.name)
def test_a_kept_figure_is_the_freshly_drawn_one(cache, tmp_path, figure):
    assert not _write(figure, tmp_path / "drawn.png")  # nothing kept yet: drawn, and kept
    assert [p.name.split("-")[0] for p in cache.iterdir()] == [figure.name]
    assert _write(figure, tmp_path / "copied.png")
    assert (tmp_path / "copied.png").read_bytes() == (tmp_path / "drawn.png").read_bytes()


@pytest.mark.parametrize("spoil", [lambda b: b[: len(b) // 2], lambda b: b[:-1] + bytes([b[-1] ^ 1]),
                                   lambda b: b"", lambda b: b"not an entry at all"],
                         ids=["torn", "one bit", "empty", "foreign"])
def test_a_spoilt_entry_is_drawn_again_and_mended(cache, tmp_path, spoil):
    figure = figures_models.FIGURE3
    _write(figure, tmp_path / "first.png")
    (entry,) = cache.iterdir()
    entry.write_bytes(spoil(entry.read_bytes()))
    assert not _write(figure, tmp_path / "again.png")
    assert (tmp_path / "again.png").read_bytes() == (tmp_path / "first.png").read_bytes()
    assert _write(figure, tmp_path / "copied.png")  # the entry is whole again


def test_an_entry_is_unpacked_only_whole():
    png = b"\x89PNG\r\n\x1a\n and the rest"
    assert figure_cache.unpack(figure_cache.pack(png)) == png
    assert figure_cache.unpack(figure_cache.pack(png)[:-1]) is None
    assert figure_cache.unpack(b"") is None


def test_the_key_follows_the_name_the_inputs_and_the_environment():
    figure = figures_models.FIGURE2
    key = figure_cache.entry_key(figure.name, figure.inputs, "env")
    wider = (dataclasses.replace(figures_models.FIG2_MODEL, beta=20.0), figures_models.FIG2_READING)
    assert figure_cache.entry_key(figure.name, figure.inputs, "env") == key
    assert figure_cache.entry_key(figure.name, wider, "env") != key
    assert figure_cache.entry_key(figure.name, (figures_models.FIG2_MODEL, 6.0), "env") != key
    assert figure_cache.entry_key(figure.name, figure.inputs, "other env") != key
    assert figure_cache.entry_key("fig3_standard_axis", figure.inputs, "env") != key


def test_the_sources_stamp_follows_every_source_file(tmp_path):
    (tmp_path / "sub").mkdir()
    for name in ("a.py", "sub/b.py"):
        (tmp_path / name).write_text("x = 1\n")
    stamp = figure_cache.sources_stamp(tmp_path)
    assert figure_cache.sources_stamp(tmp_path) == stamp
    os.utime(tmp_path / "sub" / "b.py", ns=(0, 10**9))
    touched = figure_cache.sources_stamp(tmp_path)
    assert touched != stamp
    (tmp_path / "a.py").write_text("x = 22\n")
    os.utime(tmp_path / "a.py", ns=(0, 10**9))  # another size at the same time
    assert figure_cache.sources_stamp(tmp_path) != touched


def test_the_drawing_environment_holds_matplotlibs_settings(monkeypatch):
    import matplotlib

    before = figure_cache.drawing_environment()
    figure_cache.drawing_environment.cache_clear()
    monkeypatch.setitem(matplotlib.rcParams, "font.size", matplotlib.rcParams["font.size"] + 1)
    try:
        assert figure_cache.drawing_environment() != before
    finally:
        figure_cache.drawing_environment.cache_clear()


@pytest.mark.parametrize("where", ["under a file", "a file"])
def test_a_cache_that_cannot_be_written_only_means_drawing(tmp_path, monkeypatch, where):
    (tmp_path / "file").write_text("not a directory")
    directory = tmp_path / "file" / "cache" if where == "under a file" else tmp_path / "file"
    monkeypatch.setenv(figure_cache.ENV_VAR, str(directory))
    for name in ("first.png", "second.png"):
        assert not _write(figures_models.FIGURE3, tmp_path / name)
    assert (tmp_path / "second.png").read_bytes() == (tmp_path / "first.png").read_bytes()
    assert (tmp_path / "file").read_text() == "not a directory"


def test_off_keeps_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv(figure_cache.ENV_VAR, "off")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert figure_cache.cache_directory() is None
    assert not _write(figures_models.FIGURE3, tmp_path / "a.png")
    assert not _write(figures_models.FIGURE3, tmp_path / "b.png")
    assert not (tmp_path / "xdg").exists()


def test_by_default_the_cache_lies_in_the_users_sonargrid_cache(tmp_path, monkeypatch):
    monkeypatch.delenv(figure_cache.ENV_VAR)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert figure_cache.cache_directory() == tmp_path / "xdg" / "sonargrid" / "figures"


def test_only_the_newest_entries_of_a_figure_are_kept(tmp_path):
    drawn = tmp_path / "drawn.png"
    drawn.write_bytes(b"png")
    for i in range(figure_cache.KEEP + 2):
        entry = tmp_path / "cache" / f"fig-{i:032x}.entry"
        figure_cache.keep(drawn, entry)
        os.utime(entry, ns=(0, (i + 1) * 10**9))
    other = tmp_path / "cache" / f"fig_other-{0:032x}.entry"
    figure_cache.keep(drawn, other)
    kept = sorted(p.name for p in (tmp_path / "cache").iterdir())
    assert len(kept) == figure_cache.KEEP + 1 and other.name in kept
    assert f"fig-{figure_cache.KEEP + 1:032x}.entry" in kept and f"fig-{0:032x}.entry" not in kept
