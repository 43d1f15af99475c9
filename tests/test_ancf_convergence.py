"""The ANCF decomposition study on a short horizon: spatial part falls with N, temporal with dt."""
import dataclasses

import pytest

from problem.boom import Boom
from verify import ancf_cases
from verify.studies import decomposition as ac
from verify.cache import ResultCache
from verify.runner import Runner
from verify.config import CampaignError
from verify.studies.dynamics import DynamicCampaign

NODES, LIMIT = (4, 8, 16), 48


def _campaign(dt):
    return DynamicCampaign(node_counts=(4,), tip_masses=(0.0,), profiles=("paper",), dt=dt, t_end=0.6,
                           compared_nodes=(), decomposition_nodes=NODES,
                           decomposition_limit=LIMIT)


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    runner = Runner(ResultCache(tmp_path_factory.mktemp("cache")), False, lambda s: None)
    out = {dt: ac.run_study(_campaign(dt), Boom(), runner, temporal_nodes=NODES) for dt in (2e-3, 1e-3)}
    # stand-in reference: the limit N at the finest step of the study (not a solid)
    ref_run = next(r for r in out[1e-3]["runs"] if r["n_nodes"] == LIMIT)
    reference = [{"tip_mass": 0.0, "profile": "paper", "t": ref_run["t"], "w": ref_run["w"],
                  "first_in_plane_frequency": ref_run["first_in_plane_frequency"]}]
    return out, reference, runner


def test_runs_are_cached_units(studies):
    out, _, runner = studies
    assert len(out[1e-3]["runs"]) == len(NODES) + 1 + len(NODES)       # each N and the limit at dt, N at dt / 4
    again = ac.run_study(_campaign(1e-3), Boom(), runner, temporal_nodes=NODES)
    assert [r["cache_key"] for r in again["runs"]] == [r["cache_key"] for r in out[1e-3]["runs"]]
    assert runner.reused == len(again["runs"])
    assert ac.run_study(dataclasses.replace(_campaign(1e-3), decomposition_nodes=()), Boom(), runner) == {}


def test_spatial_part_falls_with_n_and_rows_cover_every_stage(studies):
    out, reference, _ = studies
    rows = ac.decomposition(out[1e-3], reference)
    assert {(r["n_nodes"], r["stage"]) for r in rows} == {(n, s) for n in NODES + (LIMIT,)
                                                         for s in ("starting", "luffing")}
    for stage in ("starting", "luffing"):
        spatial = [next(r for r in rows if r["n_nodes"] == n and r["stage"] == stage)["spatial_swing"]
                   for n in NODES]
        assert spatial[0] > spatial[1] > spatial[2] > 0.0
    f = {r["n_nodes"]: r["frequency"] for r in rows}
    assert abs(f[4] - f[LIMIT]) > abs(f[8] - f[LIMIT]) > abs(f[16] - f[LIMIT])
    lim = [r for r in rows if r["n_nodes"] == LIMIT]
    assert all(r["spatial_swing"] is None and r["temporal_swing"] is None for r in lim)


def test_temporal_part_falls_with_dt(studies):
    out, reference, _ = studies
    coarse, fine = (ac.decomposition(out[dt], reference) for dt in (2e-3, 1e-3))
    # not the asymptotic ratio 4 on this horizon: the impulse at t = 0 excites modes with omega dt
    # near 1, whose trapezoidal phase error is not yet second order; halving dt still cuts it clearly
    for n in NODES:
        for stage in ("starting", "luffing"):
            a = next(r for r in coarse if r["n_nodes"] == n and r["stage"] == stage)["temporal_swing"]
            b = next(r for r in fine if r["n_nodes"] == n and r["stage"] == stage)["temporal_swing"]
            assert 0.0 < b < 0.7 * a


def test_report_lines_name_every_group_and_the_sensitivity(studies):
    out, reference, _ = studies
    md = "\n".join(ac.report_lines(ac.decomposition(out[1e-3], reference), out[1e-3]))
    assert "### paper profile, tip mass 0 kg" in md and "d ln A / d ln f₁" in md
    assert ac.report_lines([], {})[0].startswith("The ANCF decomposition study was not run")


def test_settings_are_checked():
    assert ac.load_settings({}, "x") == ((), 400)
    assert ac.load_settings({"decomposition_nodes": [22, 28], "decomposition_limit": 100}, "x") == ((22, 28), 100)
    with pytest.raises(CampaignError, match="must exceed"):
        ac.load_settings({"decomposition_nodes": [22, 400]}, "x")
    with pytest.raises(CampaignError, match="list of ints"):
        ac.load_settings({"decomposition_nodes": [22.5]}, "x")


@pytest.mark.parametrize("n, m", [(10, 0.0), (28, 50.0)])
def test_sparse_modes_are_the_dense_ones(n, m):
    from ancf import modes
    from ancf.assembly import assemble
    model = assemble(Boom(tip_mass=m), n)
    dense = modes.natural_modes(model, 0.0, count=4)
    f, share = ancf_cases.sparse_modes(model, 0.0, count=4)
    # the dense eigh of the whole spectrum (omega^2 over ~10 decades) keeps ~8 digits of the lowest
    assert f == pytest.approx(dense.frequencies, rel=1e-6)
    assert share == pytest.approx(dense.in_plane_fraction, abs=1e-6)


def test_a_reference_without_a_frequency_still_reports(studies):
    out, reference, _ = studies
    rows = ac.decomposition(out[1e-3], [{**reference[0], "first_in_plane_frequency": None}])
    assert rows and all(r["frequency_error"] is None and r["sensitivity"] is None for r in rows)
    assert "### paper profile" in "\n".join(ac.report_lines(rows, out[1e-3]))
