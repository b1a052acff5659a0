"""The study of `rail study` through a real dask.distributed cluster
(issue 21, "beyond one machine"; docs/python.md, "A dask.distributed
cluster"): a scheduler and two worker processes started on 127.0.0.1
(`LocalCluster(processes=True)`: each worker its own process, talking to
the scheduler over TCP, as on separate machines), one task per variant
calling `Model.with_params(...).critical_speed(...)`, gathered, compared
with the table `rail study` prints, and the cluster torn down.

`critical_speed` and `rail study --of critical-speed` compute the same
thing the same way (rail_core::stability::critical_speed), so the numbers
must be equal to the bit; the CLI's JSON prints every double exactly.
"""

import itertools
import logging

import numpy as np
import pytest

from conftest import cli_json

distributed = pytest.importorskip("distributed")

# Six variants on a 20 km/h grid to 300 km/h: a few seconds in all, most of
# it starting the cluster.
SPEEDS_KMH = "20:300:20"
# In m/s as the CLI converts "20:300:20km/h" (times 1/3.6), so that both
# front ends get the same grid to the bit.
SPEEDS = np.arange(20, 301, 20) * (1 / 3.6)
GRID = {"k_px": [2e5, 1.1e6, 2e6], "lambda_e": [0.05, 0.4]}


def critical_speed(model, params):
    """One variant: the task each worker runs (pickled with its model)."""
    return model.with_params(**params).critical_speed(SPEEDS)


def test_study_on_a_local_cluster(emu17, tmp_path):
    want = cli_json(
        "study", "emu17",
        "--vary", "k_px=" + ",".join(f"{x:e}" for x in GRID["k_px"]),
        "--vary", "lambda_e=" + ",".join(f"{x:e}" for x in GRID["lambda_e"]),
        "--speeds", f"{SPEEDS_KMH}km/h", "--plot", tmp_path / "study.svg",
    )
    # The study's JSON is column-wise (one array per parameter and quantity).
    cols = ("k_px", "lambda_e", "critical_speed_m_s")
    want = [dict(zip(cols, row)) for row in zip(*(want[k] for k in cols))]
    variants = [dict(zip(GRID, values)) for values in itertools.product(*GRID.values())]
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None, silence_logs=logging.ERROR,
    )
    try:
        with distributed.Client(cluster) as client:
            assert len(client.scheduler_info()["workers"]) == 2
            assert client.scheduler.address.startswith("tcp://127.0.0.1:")
            futures = client.map(critical_speed, [emu17] * len(variants), variants, pure=False)
            got = client.gather(futures)
            # Every result was computed and is held by a worker process.
            who = client.who_has(futures)
            assert all(who[f.key] for f in futures)
    finally:
        cluster.close()
    assert len(want) == len(got) == 6
    for row, p, v in zip(want, variants, got):
        assert (row["k_px"], row["lambda_e"]) == (p["k_px"], p["lambda_e"])
        assert (v is None and row["critical_speed_m_s"] is None) or v == row["critical_speed_m_s"], (row, v)
    # The grid has a hunting speed for the model's own conicity.
    assert got[0] is not None and 15 < got[0] < 40
