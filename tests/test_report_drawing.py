"""The report's figures drawn in worker processes: the same PNG as drawn in place, and a worker's
error raised where the report waits for its figures."""

import numpy as np
import pytest

from sonargrid_cli.geometry import Grid
from sonargrid_cli.render.figure import new_figure, place_axes
from sonargrid_cli.report import drawing, figures_sweep


def _panels():
    rng = np.random.default_rng(3)
    return [(f"map {i}\nsecond line", rng.uniform(0, 1, (12, 20))) for i in range(3)]


def _fails(path):
    raise ValueError(f"no figure for {path.name}")


@pytest.mark.skipif(drawing.default_workers() == 0, reason="figures are drawn in place on this platform")
def test_a_worker_draws_the_same_png_as_this_process(tmp_path):
    grid = Grid(0.1, 20, 12)
    drawing.Drawer(workers=0).draw(figures_sweep.maps_figure, _panels(), grid, path=tmp_path / "here.png")
    with drawing.Drawer(workers=2) as drawer:
        assert drawer.draw(figures_sweep.maps_figure, _panels(), grid, path=tmp_path / "there.png") \
            == tmp_path / "there.png"
    assert (tmp_path / "there.png").read_bytes() == (tmp_path / "here.png").read_bytes()
    assert set(drawer.seconds) == {"there"} and all(s >= 0 for s in drawer.seconds["there"])


@pytest.mark.parametrize("workers", [0, 1])
def test_a_figure_that_fails_fails_the_report(tmp_path, workers):
    with pytest.raises(ValueError, match="no figure for x.png"):
        with drawing.Drawer(workers=workers) as drawer:
            drawer.draw(_fails, path=tmp_path / "x.png")


def test_fixed_margins_and_gaps_are_in_inches():
    fig = new_figure(10, 6)
    axes = fig.subplots(2, 3)
    place_axes(fig, left=0.8, right=0.2, bottom=0.5, top=0.4, wspace=0.6, hspace=1.0)
    boxes = [ax.get_position() for ax in axes.flat]
    assert boxes[0].x0 * 10 == pytest.approx(0.8) and boxes[2].x1 * 10 == pytest.approx(9.8)
    assert boxes[3].y0 * 6 == pytest.approx(0.5) and boxes[0].y1 * 6 == pytest.approx(5.6)
    assert (boxes[1].x0 - boxes[0].x1) * 10 == pytest.approx(0.6)
    assert (boxes[0].y0 - boxes[3].y1) * 6 == pytest.approx(1.0)
