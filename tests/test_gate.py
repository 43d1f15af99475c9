"""The CI gate: ANCF-FFR with 28 nodes against the real dolfinx reference, below 1 % in every case.

The reference is computed here, in CI, by the quick campaign (verify/campaigns/paper.toml, [quick]):
the 3D Q2 solid on the coarse (131 x 2 x 2) and paper (262 x 4 x 4) levels, rigid-arm supports,
the paper level judged, its own error estimated from the two levels (order 2 assumed). The results
go to the session's temporary cache (tests/conftest.py), never to reports/cache.
"""
import copy
import html as html_lib
import json
import math

import pytest

from problem.boom import PAPER
from verify import baseline, metrics
from verify.ancf_cases import static_case
from verify.verdict import evaluate

pytestmark = pytest.mark.solid


def test_28_nodes_within_one_percent_of_the_3d_reference(quick):
    campaign, results = quick
    verdict = evaluate(results)
    gated = [r for r in verdict["static"]["rows"] if r["gated"]]
    assert len(gated) == 10                                   # 5 angles x 2 masses
    print("\nN = 28 against the 3D reference (paper level):")
    for r in gated:
        print(f"  phi = {r['angle_deg']:4.0f} deg, m = {r['tip_mass']:4.0f} kg: w = {1e3 * r['w_ancf']:9.3f} mm, "
              f"reference {1e3 * r['w_ref']:9.3f} mm (own error ~{100 * r['ref_error']:.3f} %), "
              f"error {100 * r['rel_error']:.3f} %")
    # The judge must be much sharper than what it judges: its own estimated error below a quarter of 1 %,
    # and estimated (two levels: order 2 assumed), not taken as 0.
    assert all(0 < r["ref_error"] < 0.25 * campaign.tolerance for r in gated)
    assert {r["ref_rule"] for r in gated} == {"assumed-order"}
    assert verdict["static"]["passed"] and verdict["passed"], "; ".join(verdict["failing"])


@pytest.mark.parametrize("factor", [1.02, 0.98])
def test_the_gate_fails_for_a_perturbed_stiffness(quick, factor):
    # The same reference, an ANCF model whose Young's modulus is off by 2 %: every case must fail.
    campaign, results = quick
    perturbed = copy.deepcopy(results)
    boom = PAPER.with_(youngs_modulus=factor * PAPER.youngs_modulus)
    perturbed["ancf"] = [static_case(boom.with_(tip_mass=r["tip_mass"]), r["n_nodes"], r["angle_deg"],
                                     element=r["element"]) for r in results["ancf"]]
    verdict = evaluate(perturbed)
    assert not verdict["passed"] and len(verdict["static"]["failing"]) == 10
    assert all("not below 1 %" in f for f in verdict["failing"])


def test_an_unconverged_reference_is_judged_by_its_spread_and_says_so(quick):
    """Three levels that do not converge monotonically (the paper level's responses moved beyond the
    coarse one's): the reference's own error is the spread of the levels, never 0, and the verdict says
    it judged with an unconverged reference."""
    campaign, results = quick
    bent = copy.deepcopy(results)
    coarse, paper = bent["solid_levels"]["coarse"], bent["solid_levels"]["paper"]
    fine = copy.deepcopy(paper)
    fine["cells"] = [393, 6, 6]
    paper["unit"] = {k: v + 1.5 * (v - coarse["unit"][k]) for k, v in paper["unit"].items()}   # overshoot
    bent["solid_levels"]["fine"] = fine
    bent["campaign"]["solid_levels"] = ["coarse", "paper", "fine"]
    bent["campaign"]["judged_by"] = "extrapolated"
    verdict = evaluate(bent)
    ref = verdict["static"]["reference"]
    assert {r["rule"] for r in ref} == {"spread"}
    for r in ref:
        spread = max(r["levels"].values()) - min(r["levels"].values())
        assert r["error"] == pytest.approx(spread / abs(r["levels"]["fine"])) and r["error"] > 0
    assert any("unconverged reference" in n for n in verdict["notes"])


def test_numbers_hold_against_the_committed_baseline(quick):
    campaign, results = quick
    new = baseline.snapshot(results, evaluate(results), campaign.boom)
    old = json.loads(baseline.BASELINE.read_text())
    moved = baseline.differences(new, old)
    assert not moved, "moved against verify/baseline/paper-quick.json:\n" + "\n".join(moved)


def test_baseline_comparison_names_what_moved():
    old = json.loads(baseline.BASELINE.read_text())
    new = copy.deepcopy(old)
    key = next(iter(new["ancf"]))
    new["ancf"][key] *= 1 + 1e-6
    moved = baseline.differences(new, old)
    assert len(moved) == 1 and key in moved[0] and "change -1.00e-06" in moved[0]   # w < 0 grew by 1e-6


def test_report_of_the_quick_campaign(quick, tmp_path):
    import os
    from verify.report import write_report
    campaign, results = quick
    verdict = evaluate(results)
    out = write_report(results, verdict, tmp_path / "report")
    html = (out / "index.html").read_text()
    md = (out / "summary.md").read_text()
    for name in ("deflection_m0.png", "deflection_m50.png", "error_vs_nodes.png", "mesh_convergence.png",
                 "solid_and_ancf_3d.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    assert html.count("data:image/png;base64,") >= 5
    assert "Acceptance at N = 28" in html and "PASS" in html
    acceptance = md.split("## Acceptance")[1].split("##")[0]
    assert acceptance.count("| pass |") == 10
    # Provenance: the versions the solid processes imported, the mesh files and dofs they used
    prov = results["provenance"]
    import dolfinx
    assert prov["imported_by_solid_processes"]["dolfinx"] == dolfinx.__version__
    for level in ("coarse", "paper"):
        rec = results["solid_levels"][level]
        assert prov["meshes"][level]["file"] == rec["mesh"] and rec["mesh"].endswith(".msh")
        assert prov["meshes"][level]["dofs"] == rec["dofs"] > 0
        shown = html_lib.escape(f'"file": "{rec["mesh"]}"')
        assert shown in html and html_lib.escape(f'"dofs": {rec["dofs"]}') in html
    stored = json.loads((out / "results.json").read_text())
    assert stored["verdict"]["passed"] is verdict["passed"] is True
    assert len(stored["verdict"]["static"]["rows"]) == 50
    # Files a colleague or a web server can read: the umask's permissions, not mkstemp's 0600
    mask = os.umask(0)
    os.umask(mask)
    for f in out.rglob("*"):
        assert f.stat().st_mode & 0o777 == (0o777 if f.is_dir() else 0o666) & ~mask, f.name
    assert not math.isnan(verdict["static"]["reference_error_max"])


BLOCK_SOLID = ("import sys\n"
               "for name in ('dolfinx', 'petsc4py', 'slepc4py', 'mpi4py', 'ufl', 'ffcx', 'basix', 'gmsh'):\n"
               "    sys.modules[name] = None          # import of it raises ImportError\n"
               "from verify.__main__ import main\n"
               "sys.exit(main(sys.argv[1:]))\n")


def test_the_report_is_rebuilt_from_results_json_without_dolfinx(quick, tmp_path):
    """`python -m verify report results.json` in a process where dolfinx, PETSc and gmsh cannot be
    imported: the same summary (numbers, verdict, provenance as recorded) and every figure."""
    import subprocess
    import sys
    from verify.cache import ROOT
    from verify.report import write_report
    campaign, results = quick
    verdict = evaluate(results)
    first = write_report(results, verdict, tmp_path / "first")
    out = subprocess.run([sys.executable, "-c", BLOCK_SOLID, "report", str(first / "results.json"),
                          "--out", str(tmp_path / "again")], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "PASS" in out.stdout
    again = tmp_path / "again"
    assert (again / "summary.md").read_text() == (first / "summary.md").read_text()
    assert sorted(p.name for p in again.glob("*.png")) == sorted(p.name for p in first.glob("*.png"))
    assert json.loads((again / "results.json").read_text())["verdict"] == json.loads(
        (first / "results.json").read_text())["verdict"]


def test_report_of_a_missing_or_broken_results_file(tmp_path):
    from verify.__main__ import main
    assert main(["report", str(tmp_path / "none.json")]) == 2
    (tmp_path / "bad.json").write_text("{\"results\": 1")
    assert main(["report", str(tmp_path / "bad.json")]) == 2
    (tmp_path / "other.json").write_text("{\"x\": 1}")
    assert main(["report", str(tmp_path / "other.json")]) == 2
    assert not (tmp_path / "index.html").exists()


def test_support_realizations_beyond_their_target_are_named(quick):
    """A second realization of the supports that moves every unit response by 0.2 % (target 0.1 %) is
    named in the verdict's notes; one that agrees is not."""
    campaign, results = quick
    same = copy.deepcopy(results)
    same["support_check"] = copy.deepcopy(results["solid_levels"]["paper"])
    assert not any("realizations of the supports" in n for n in evaluate(same)["notes"])
    off = copy.deepcopy(same)
    off["support_check"]["unit"] = {k: 1.002 * v for k, v in off["support_check"]["unit"].items()}
    assert any("differ by up to 0.200 %" in n for n in evaluate(off)["notes"])


def test_a_wall_check_beyond_the_reference_error_target_is_named(quick):
    """A wall check (a box's level solved again with more cells through each wall) that moves every unit
    response by 0.1 % (target of the reference's own error: 0.1 %) is named in the notes and shown in the
    reference table; one that agrees is not named."""
    from verify.studies import static
    campaign, results = quick
    same = copy.deepcopy(results)
    same["wall_check"] = copy.deepcopy(results["solid_levels"]["coarse"]) | {"wall_cells": 4}
    assert not any("cells through each wall" in n for n in evaluate(same)["notes"])
    off = copy.deepcopy(same)
    off["wall_check"]["unit"] = {k: 1.0015 * v for k, v in off["wall_check"]["unit"].items()}
    assert any("through each wall move the reference by up to 0.150 %" in n for n in evaluate(off)["notes"])
    ref = {(r["angle_deg"], r["tip_mass"]): r for r in evaluate(off)["static"]["reference"]}
    table = static.reference_table(off, ref, None, None, metrics.check_difference(off, "wall_check"))
    assert "wall check (%)" in table[0] and all("| 0.1500 |" in line for line in table[2:])
