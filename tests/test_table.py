"""`boomcheck table` (verify/table.py, verify/__main__.py cmd_table): only the method asked for, the
comparison columns on request, and a process that imports only the solver."""
import csv
import json
import subprocess
import sys

import pytest

from ancf.assembly import assemble
from problem.boom import PAPER
from tests.cli import ROOT
from verify import ancf_cases
from verify.__main__ import main
from verify.ancf_cases import case_record


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_the_table_computes_only_the_method_asked_for(tmp_path, monkeypatch, capsys):
    def refuse(*args, **kwargs):
        raise AssertionError("a method the table was not asked for was computed")
    monkeypatch.setattr(ancf_cases, "split_iteration", refuse)
    monkeypatch.setattr(ancf_cases, "partitioned_newton", refuse)
    out = tmp_path / "t.csv"
    assert main(["table", "--angles", "0", "30", "--csv", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "split-Newton" not in printed and "split iteration" not in printed
    rows = _rows(out)
    assert len(rows) == 20 and rows[0]["method"] == "newton"
    assert not [k for k in rows[0] if "split" in k or "partitioned" in k]
    for r in rows:
        assert r["w_ancf"] == r["w_newton"]
    monkeypatch.undo()
    assert main(["table", "--angles", "0", "--method", "partitioned-newton", "--csv", str(out)]) == 0
    rows = _rows(out)
    assert "w_newton" not in rows[0] and all(r["w_ancf"] == r["w_partitioned"] for r in rows)


def test_compare_gives_the_comparison_columns_and_the_campaigns_record(tmp_path, capsys):
    alone, both = tmp_path / "alone.csv", tmp_path / "both.csv"
    assert main(["table", "--angles", "45", "--csv", str(alone)]) == 0
    assert main(["table", "--angles", "45", "--compare", "--csv", str(both)]) == 0
    printed = capsys.readouterr().out
    assert "split-Newton" in printed and "part.-Newton" in printed and "partitioned Newton" in printed
    rows, compared = _rows(alone), _rows(both)
    model = assemble(PAPER, 4)
    assert list(compared[0]) == list(case_record(model, 45.0))            # the campaign's columns, in order
    for r, c in zip(rows, compared):
        assert r["w_newton"] == c["w_newton"] and r["newton_iterations"] == c["newton_iterations"]
        assert abs(float(c["split_minus_newton"])) < 1e-5 * abs(float(c["w_newton"]))


def test_a_record_of_one_method_is_the_campaigns_record_cut_down():
    model = assemble(PAPER.with_(tip_mass=50.0), 10)
    full = case_record(model, 30.0, "split-iteration", 0.2)
    one = case_record(model, 30.0, "split-iteration", 0.2, methods=("newton",))   # what --second-order needs
    assert set(one) < set(full) and {"w_split", "w_newton", "split_minus_newton", "newton_seconds"} <= set(one)
    assert "w_partitioned" not in one and "partitioned_iterations" not in one
    for k in one:
        if not k.endswith("seconds") and k != "constraint_residual":   # full: max over Newton and partitioned
            assert one[k] == full[k], k
    assert one["w_ancf"] == one["w_split"]


IMPORTS = ("import json, sys\n"
           "from verify.__main__ import main\n"
           "code = main(['table', '--angles', '0', '--csv', sys.argv[1]])\n"
           "print(json.dumps([code, sorted(sys.modules)]))\n")


def test_the_table_imports_only_the_solver(tmp_path):
    out = subprocess.run([sys.executable, "-c", IMPORTS, str(tmp_path / "t.csv")], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    code, modules = json.loads(out.stdout.splitlines()[-1])
    assert code == 0
    roots = {m.split(".")[0] for m in modules}
    assert not roots & {"matplotlib", "pyvista", "dolfinx", "gmsh", "PIL", "petsc4py", "mpi4py", "ufl"}
    unused = {"verify.campaign", "verify.report", "verify.page", "verify.studies", "verify.runner"}
    assert not unused & set(modules)


@pytest.mark.parametrize("flag", [[], ["--compare"]])
def test_the_second_order_table_runs_with_any_method(tmp_path, flag, capsys):
    out = tmp_path / "t.csv"
    assert main(["table", "--angles", "60", "--method", "split-iteration", "--second-order", *flag,
                 "--csv", str(out)]) == 0
    assert "second-order ANCF-FFR" in capsys.readouterr().out
    rows = _rows(out)
    assert {"w_split", "w_newton", "w_second_order"} <= set(rows[0])
    assert ("w_partitioned" in rows[0]) == bool(flag)
