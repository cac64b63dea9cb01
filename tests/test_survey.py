"""A survey's drives in this process, in two local workers and on a Dask cluster: the same
passes and records (the per-drive stage is deterministic; only the order of finishing differs)."""

import pandas as pd
import pytest

from roadss.network.fleet import simulate_fleet
from roadss.network.referencing import segments
from roadss.workflows.survey import read_manifest, survey


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("fleet")
    fleet = simulate_fleet(out, km=1.5, n_vehicles=2, n_drives=2, n_periods=1, random_state=5)
    return fleet, read_manifest(out / "manifest.csv"), segments(fleet.network, 100.0)


def _same(a, b):
    pd.testing.assert_frame_equal(a[0], b[0])
    pd.testing.assert_frame_equal(a[1], b[1])


@pytest.mark.slow
def test_local_workers_and_dask_give_the_same_survey(small):
    distributed = pytest.importorskip("dask.distributed")
    fleet, manifest, table = small
    here = survey(manifest, fleet.network, table)
    # drives at 0.5-23 m/s with stops: the sign check, fitted at the whole drive's mean speed,
    # called up to three channels flipped; it takes the steadiest excerpt now
    assert here[0]["refused"].isna().all(), here[0]["refused"].tolist()
    assert len(here[0]) == 2 and (here[1]["excluded"] == "").sum() > 0
    _same(here, survey(manifest, fleet.network, table, workers=2))
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster) as client:
            _same(here, survey(manifest, fleet.network, table, scheduler="dask", address=client))
