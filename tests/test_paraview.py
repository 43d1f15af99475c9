"""The ParaView files of the quick report (verify/studies/paraview.py, reference/fields.py) read back as
ParaView reads them (VTK's XDMF reader; meshio for the .vtu): the solid's tip displacement is the
report's number for its level, the ANCF centre line's is the report's w at N = 28, the dynamic series
ends at the run's w(t_end), the files are small, and the report lists them all."""
import math
from pathlib import Path

import meshio
import numpy as np
import pytest

from meshes.boom_mesh import level_cells
from problem.boom import boom_from_dict, frame
from problem import luffing
from verify import metrics, xdmf
from verify.studies import paraview

pytestmark = pytest.mark.solid


@pytest.fixture(scope="module")
def report(quick_report):
    return quick_report


def _cell_volumes(path):
    """Each cell's volume as VTK computes it from the file (vtkCellSizeFilter), m^3."""
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    reader = vtk.vtkXdmfReader()
    reader.SetFileName(str(path))
    sizes = vtk.vtkCellSizeFilter()
    sizes.SetInputConnection(reader.GetOutputPort())
    sizes.Update()
    grid = sizes.GetOutputDataObject(0)
    if grid.IsA("vtkMultiBlockDataSet"):
        grid = grid.GetBlock(0)
    return vtk_to_numpy(grid.GetCellData().GetArray("Volume"))


def _tip(points, boom):
    return int(np.argmin(np.linalg.norm(points - [boom.length, 0.0, 0.0], axis=1)))


def test_the_solid_fields_hold_the_reports_tip_deflection(report):
    campaign, results, out = report
    boom = boom_from_dict(results["campaign"]["boom"])
    solid = paraview.solid_fields(results)
    level = solid["level"]
    assert level == campaign.solid_levels[-1]
    ref = metrics.reference_values(results)
    summary = (out / "summary.md").read_text()
    assert len(solid["files"]) == len(campaign.cases()) == 10
    nx, ny, nz = level_cells(level, boom)
    cells = nx * ny * nz // 2                                                # the half model z >= 0
    for f in solid["files"]:
        path = out / "paraview" / Path(f["file"]).with_suffix(".xdmf")
        (grid,) = xdmf.read(path)
        assert {"displacement", "von_mises_stress"} <= set(grid)              # both fields in the file
        assert grid["cells"] == cells                                         # one hexahedron per cell
        # each hexahedron's vertices in VTK's order: every cell's volume positive, and together the half boom
        volumes = _cell_volumes(path)
        half_boom = boom.length * boom.height * boom.width / 2
        assert volumes.min() > 0 and volumes.sum() == pytest.approx(half_boom, rel=1e-6)
        tip = _tip(grid["points"], boom)
        assert np.linalg.norm(grid["points"][tip] - [boom.length, 0, 0]) < 1e-6   # a vertex on the tip point
        w_file = grid["displacement"][tip, 1]
        w_report = ref[(f["angle_deg"], f["tip_mass"])]["levels"][level]
        # the field is the static unit's own unit solutions combined: its w is the report's to round-off
        assert f["w"] == pytest.approx(w_report, rel=1e-11)
        assert w_file == pytest.approx(w_report, rel=1e-6), (f["file"], w_file, w_report)     # float32
        # The file keeps the vertices of the Q2 field: its largest stress is no larger than the solid's
        # over all 27 nodes of a cell, and below it by well under 1 % for a field smooth at the mesh's
        # scale; the report quotes both.
        vertex_max = float(grid["von_mises_stress"].max())
        assert 0.99 * f["von_mises_max"] <= vertex_max <= f["von_mises_max"] * (1 + 1e-6)
        assert (f"largest von Mises stress {f['von_mises_max'] / 1e6:.2f} MPa ({vertex_max / 1e6:.2f} MPa "
                "at the cells' vertices" in summary)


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
    from verify.studies.paraview import FRAME_SECONDS
    for run in runs:
        name = f"ancf_dynamic_{run['profile']}_m{run['tip_mass']:g}_N{run['n_nodes']}.xdmf"
        steps = xdmf.read(out / "paraview" / name)
        assert steps[-1]["time"] == pytest.approx(run["t"][-1])
        assert len(steps) == round(run["t"][-1] / FRAME_SECONDS) + 1
        assert math.isclose(steps[10]["time"], 10 * FRAME_SECONDS, rel_tol=1e-9)
        phi = luffing.PROFILES[run["profile"]](run["t"][-1])[0]
        w_file = frame(phi)[:, 1] @ steps[-1]["deflection"][-1]                 # the tip node is the last
        assert w_file == pytest.approx(run["w"][-1], abs=3e-8)                   # deflections kept in float32
        assert steps[-1]["cells"] == run["n_nodes"] - 1


def test_the_report_lists_every_paraview_file(report):
    campaign, results, out = report
    page = (out / "index.html").read_text()
    top = [p for p in (out / "paraview").iterdir() if p.suffix in (".xdmf", ".vtu")]
    shaped = [r for r in results["dynamic"]["runs"]["ancf"] if "shape" in r]
    assert len(top) == 2 * len(campaign.cases()) + len(shaped) and shaped
    for p in top:
        assert f"paraview/{p.name}" in page, p.name



def test_the_report_is_small(report):
    """results.json under 2 MB (its series in results.npz beside it), the ParaView files of the quick
    campaign's two levels well under the full campaign's 15 MB budget."""
    campaign, results, out = report
    size = lambda p: sum(f.stat().st_size for f in p.rglob("*") if f.is_file()) if p.is_dir() else p.stat().st_size
    assert size(out / "results.json") < 2e6 and (out / "results.npz").is_file()
    assert size(out / "paraview") < 5e6
