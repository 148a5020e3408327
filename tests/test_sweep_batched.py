"""The batched evaluation (Bayes, Dempster-Shafer: one pass per batch of sets) gives the per-set rows, column for column."""

from __future__ import annotations

import numba
import numpy as np
import pandas as pd
import pytest

from sonargrid_cli.fusion.bayes import batch_size, build_map, build_maps
from sonargrid_cli.models import make_model
from sonargrid_cli.sweep import load_config
from sonargrid_cli.sweep.evaluate import Task, run_task, task_table_dirs
from sonargrid_cli.sweep.prepare import prepare
from sonargrid_cli.sweep.runner import batch_order

from .test_sweep_run import make_config


def _task(tmp_path, keys, inputs, config, order):
    points, labels = inputs.points, inputs.labels
    np.save(tmp_path / "truth.npy", inputs.truth)
    return Task(task_table_dirs(tmp_path, keys), str(tmp_path / "truth.npy"), config.model,
                tuple(points.columns), tuple(order), tuple(tuple(float(v) for v in points.loc[i]) for i in order),
                config.metrics.threshold, tuple(config.metrics.window), True, "b1",
                tuple((labels.at[i, "model"], labels.at[i, "fusion"]) for i in order),
                tuple(dict.fromkeys(labels["fusion"])))


@pytest.mark.parametrize("fusion", ["bayes", "dempster-shafer"])
def test_batched_rows_equal_the_per_set_rows_on_every_column(tmp_path, fusion):
    config = load_config(make_config(tmp_path, p5="[6, 15, 40]", steps=40, extra=f"fusion: {fusion}\n",
                                     true_poses=True))
    inputs = prepare(config, table_dir=tmp_path / "tables")
    order = batch_order(list(inputs.points.index), inputs.points, inputs.labels)
    # extents batch together, the widest cone (the longest tasks) first
    extents = [(inputs.points.at[i, "p5"], inputs.points.at[i, "p3"]) for i in order]
    assert extents == sorted(extents, key=lambda e: (-e[0], e[1]))
    task = _task(tmp_path, tuple(inputs.tables), inputs, config, order)
    rows, maps, _ = run_task(task)
    ref_rows, ref_maps, _ = run_task(task, batch=False)
    got, want = pd.DataFrame(rows), pd.DataFrame(ref_rows)
    assert list(got.columns) == list(want.columns) and len(got) == 24
    assert got["error"].isna().all() and set(got["fusion"]) == {fusion}
    new = ["heldout_halves_auc", "forward_halves_ll", "heldout_auc", "heldout_ll", "forward_ll", "truth_auc",
           "truth_ll", "loc_rms_mm", "loc_p95_mm", "loc_heading_deg", "nav_success"]
    assert got[new].notna().all().all() and (got[["heldout_auc", "truth_auc"]] > 0.5).all().all()
    assert got[new].nunique().min() > 1  # the maps differ, and so do their scores
    assert got["loc_odometry_rms_mm"].nunique() == 1  # the degraded odometry is the same for every map
    if fusion == "dempster-shafer":  # the rule's own columns, batched too
        assert got["ds_total_conflict"].notna().all() and got["vsdns"].isna().all()
    for name in want.columns:
        if name in ("build_ms", "error", "model", "fusion"):
            continue
        np.testing.assert_allclose(got[name].to_numpy(float), want[name].to_numpy(float), rtol=1e-12, atol=0,
                                   err_msg=name)
        assert got[name].dtype == want[name].dtype, name
    assert np.array_equal(maps, ref_maps)


def test_build_maps_equals_build_map_per_set_with_mixed_cones(tmp_path):
    config = load_config(make_config(tmp_path, steps=30))
    table = prepare(config).tables["a"]
    models = [make_model("proposed", p1=0.05, p2=0.2, p3=p3, p4=0.95, p5=p5)
              for p5, p3 in ((40, 1.5), (6, 0.25), (15, 1.0))]
    batch = build_maps(table, models, parts=2)
    for k, model in enumerate(models):
        one = build_map(table, model, parts=2)
        assert np.array_equal(batch.part_logodds[k], one.part_logodds)
        assert np.array_equal(batch.count[k], one.count)
        assert np.array_equal(batch.total[k], one.total) and np.array_equal(batch.total_sq[k], one.total_sq)
        assert np.array_equal(batch.posteriors()[k], one.posterior())


def test_batch_size_bounds_the_state_by_cells():
    from sonargrid_cli.fusion.bayes import BATCH_CELLS

    assert BATCH_CELLS == 2**20  # the README's and maps' figures: 104 sets at 100 x 100, 6 at 400 x 400
    assert batch_size(100 * 100) == 104
    assert batch_size(400 * 400) == 6
    assert batch_size(10**8) == 1  # a grid larger than the bound still gets one set per pass
    for n in (1, 7, 10_000, 40_000, 160_000, 2**20, 2**20 + 1):
        k = batch_size(n)
        assert k == 1 or k * n <= BATCH_CELLS < (k + 1) * n


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="uncompiled: there are no compiled signatures to count")
def test_warm_up_compiles_the_batched_kernel_for_the_workers_memory_mapped_tables(tmp_path):
    from sonargrid_cli.geometry import GeometryTable
    from sonargrid_cli.fusion import walk
    from sonargrid_cli.fusion.bayes_kernels import bayes_update_many
    from sonargrid_cli.sweep.evaluate import warm_up

    config = load_config(make_config(tmp_path, steps=20))
    prepare(config, table_dir=tmp_path / "tables")
    assert warm_up(("proposed", "no-such-model")) > 0  # a model it cannot build is left to the points
    kernel = walk.specialise(walk.walk_many, "proposed", bayes_update_many)
    before = set(kernel.signatures)
    table = GeometryTable.load(tmp_path / "tables" / "a", mmap=True)  # as a worker loads it
    model = make_model("proposed", p5=10.0)
    build_maps(table, [model, model], moments=False)
    build_maps(table, [model], parts=2)
    assert set(kernel.signatures) == before  # nothing compiled anew


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="uncompiled: there are no compiled signatures to count")
def test_warm_up_compiles_the_measures_passes_for_a_sweeps_batch(tmp_path):
    from sonargrid_cli.metrics import stack_loops
    from sonargrid_cli.sweep.evaluate import _batch_measures, warm_up

    config = load_config(make_config(tmp_path, steps=20))
    inputs = prepare(config, table_dir=tmp_path / "tables")
    warm_up(())
    from sonargrid_cli.metrics import heldout, ranking

    passes = [f for module in (stack_loops, heldout, ranking) for f in vars(module).values()
              if isinstance(f, numba.core.registry.CPUDispatcher) and not f.__name__.startswith("_traverse")
              and f.__name__ != "_axis_samples"]
    assert len(passes) >= 9
    before = {f: set(f.signatures) for f in passes}
    models = [make_model("proposed", p5=10.0), make_model("proposed", p5=10.0, p2=0.1)]
    from sonargrid_cli.sweep.measures import load_context

    ctx = load_context(str(tmp_path / "tables"), "b1", inputs.grid, inputs.truth,
                       config.metrics.measure_options())
    columns, _ = _batch_measures(inputs.tables, "bayes", models, inputs.truth, 0.5, (3, 3), ctx)
    assert np.isfinite(columns["vsdns"][1]).all() and np.isfinite(columns["map_score"][1]).all()
    assert {f: set(f.signatures) for f in passes} == before  # nothing compiled anew


def test_build_ds_maps_equals_build_ds_map_per_set(tmp_path):
    from sonargrid_cli.fusion.dempster import build_ds_map, build_ds_maps

    config = load_config(make_config(tmp_path, steps=30))
    table = prepare(config).tables["a"]
    models = [make_model("proposed", p1=1 - p4, p2=p2, p3=p3, p4=p4, p5=p5)
              for p5, p3 in ((40, 1.5), (6, 0.25)) for p4 in (0.95, 0.98) for p2 in (0.0, 0.2)]
    for parts in (1, 2):
        batch = build_ds_maps(table, models, parts=parts)
        for k, model in enumerate(models):
            one = build_ds_map(table, model, parts=parts)
            assert np.array_equal(batch.masses[k], one.masses)
            assert np.array_equal(batch.conflict[k], one.conflict) and np.array_equal(batch.updates[k], one.updates)
            assert np.array_equal(batch.total_conflict_events[k], one.total_conflict_events)
            assert np.array_equal(batch.posteriors()[k], one.posterior())
            assert {n: v[k] for n, v in batch.measures().items()} == one.measures()
        if parts == 2:
            assert np.array_equal(batch.part_posteriors(1)[0], build_ds_map(table, models[0], parts=2).part_posterior(1))


@pytest.mark.parametrize("models, workers", [(("proposed",), 2), (("proposed",), 1), (("elfes", "mrpt", "ros"), 2),
                                             ((), 3), (("proposed", "ros"), 5)])
def test_warm_up_tasks_deal_each_kernel_and_the_measures_to_one_worker(models, workers):
    from sonargrid_cli.sweep.evaluate import warm_up_tasks

    tasks = warm_up_tasks(models, workers)
    assert 1 <= len(tasks) <= workers
    dealt = [m for share, _ in tasks for m in share]
    assert sorted(dealt) == sorted(models)  # each kernel compiled once, by one worker
    assert [measures for _, measures in tasks].count(True) == 1
    assert all(share or measures for share, measures in tasks)  # no idle warm-up task
