"""The ParaView files of the quick report (verify/paraview.py, reference/fields.py) read back with
meshio: the solid's tip displacement is the report's number for its level, the ANCF centre line's is
the report's w at N = 28, the dynamic series ends at the run's w(t_end), and the report lists them all."""
import math
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from ancf.problem import boom_from_dict, frame
from ancf import luffing
from verify import metrics

pytestmark = pytest.mark.solid


@pytest.fixture(scope="module")
def report(quick_report):
    return quick_report


def _tip(points, boom):
    return int(np.argmin(np.linalg.norm(points - [boom.length, 0.0, 0.0], axis=1)))


def test_the_solid_fields_hold_the_reports_tip_deflection(report):
    campaign, results, out = report
    boom = boom_from_dict(results["campaign"]["boom"])
    solid = results["paraview"]["solid"]
    level = solid["level"]
    assert level == campaign.solid_levels[-1]
    ref = metrics.reference_values(results)
    assert len(solid["files"]) == len(campaign.cases()) == 10
    for f in solid["files"]:
        path = out / "paraview" / f["file"]
        assert "von_mises_stress" in path.read_text()                      # both fields in the file
        with meshio.xdmf.TimeSeriesReader(str(path)) as r:
            points, cells = r.read_points_cells()
            _, data, _ = r.read_data(0)
        assert cells[0].type == "hexahedron27"
        tip = _tip(points, boom)
        assert np.linalg.norm(points[tip] - [boom.length, 0, 0]) < 1e-12    # a Q2 node sits on the tip point
        w_file = data["displacement"][tip, 1]
        w_report = ref[(f["angle_deg"], f["tip_mass"])]["levels"][level]
        assert w_file == pytest.approx(w_report, rel=1e-9), (f["file"], w_file, w_report)


def test_the_ancf_centre_lines_hold_the_reports_w_at_28_nodes(report):
    campaign, results, out = report
    boom = boom_from_dict(results["campaign"]["boom"])
    rows = {(r["angle_deg"], r["tip_mass"]): r for r in metrics.comparison(results) if r["gated"]}
    for (a, m), row in rows.items():
        mesh = meshio.read(out / "paraview" / f"ancf_N{campaign.gated_nodes}_phi{a:g}_m{m:g}.vtu")
        tip = _tip(mesh.points - mesh.point_data["displacement"], boom)       # the rigid tip point
        assert mesh.cells[0].type == "line" and len(mesh.cells[0].data) == len(mesh.points) - 1
        assert mesh.point_data["displacement"][tip, 1] == pytest.approx(row["w_newton"], rel=1e-9)


def test_the_dynamic_series_ends_at_the_runs_w(report):
    campaign, results, out = report
    runs = [r for r in results["dynamic"]["runs"]["ancf"] if "shape" in r]
    assert {r["n_nodes"] for r in runs} == set(campaign.dynamic.compared_nodes)
    for run in runs:
        pvd = out / "paraview" / f"ancf_dynamic_{run['profile']}_m{run['tip_mass']:g}_N{run['n_nodes']}.pvd"
        sets = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
        assert len(sets) == len(run["shape"]["t"]) and float(sets[-1].get("timestep")) == pytest.approx(run["t"][-1])
        last = meshio.read(pvd.parent / sets[-1].get("file"))
        phi = luffing.PROFILES[run["profile"]](run["t"][-1])[0]
        w_file = frame(phi)[:, 1] @ last.point_data["deflection"][-1]           # the tip node is the last
        assert w_file == pytest.approx(run["w"][-1], abs=3e-8)                   # deflections kept in float32
        assert math.isclose(float(sets[10].get("timestep")), run["shape"]["t"][10])


def test_the_report_lists_every_paraview_file(report):
    campaign, results, out = report
    page = (out / "index.html").read_text()
    top = [p for p in (out / "paraview").iterdir() if p.suffix in (".xdmf", ".vtu", ".pvd")]
    shaped = [r for r in results["dynamic"]["runs"]["ancf"] if "shape" in r]
    assert len(top) == 2 * len(campaign.cases()) + len(shaped) and shaped
    for p in top:
        assert f"paraview/{p.name}" in page, p.name

