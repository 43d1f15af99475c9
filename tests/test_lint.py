"""The linter (ruff, configured in pyproject.toml) over the whole tree: unused imports and names,
undefined names, lines beyond the chosen length."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_finds_nothing():
    out = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "."], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert "No module named ruff" not in out.stderr, "ruff is a dev dependency: make setup installs it"
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-1000:]


# The solid's modules: dolfinx, PETSc and MPI, and the reference modules that import them. verify/ runs the solid
# only in subprocesses (python -m reference), so none of these is imported by the campaign's process.
SOLID_MODULES = ("dolfinx", "petsc4py", "slepc4py", "mpi4py", "basix", "ufl", "ffcx", "reference.fenicsx",
                 "reference.solid", "reference.supports", "reference.modal", "reference.nonlinear",
                 "reference.fields", "reference.solid_dynamics")


def _imports_of(path: Path) -> set[str]:
    import ast
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1]) if node.level else ""
            module = ".".join(x for x in (base, node.module or "") if x)
            names |= {module} | {f"{module}.{a.name}" for a in node.names}
    return names


def test_no_module_of_verify_imports_the_solid():
    """Issue 36: no module under verify/ imports dolfinx or the solid's modules, at module level or in a
    function (the 3D picture's field is a solid job too)."""
    found = {}
    for path in sorted((ROOT / "verify").rglob("*.py")):
        bad = {n for n in _imports_of(path) for m in SOLID_MODULES if n == m or n.startswith(m + ".")}
        if bad:
            found[str(path.relative_to(ROOT))] = sorted(bad)
    assert not found, found


def test_verify_imports_with_dolfinx_unimportable():
    """Every module of verify/ imports in a process where dolfinx, PETSc and MPI cannot be imported."""
    modules = sorted(".".join(p.relative_to(ROOT).with_suffix("").parts) for p in (ROOT / "verify").rglob("*.py")
                     if p.name != "__main__.py" or p.parent.name == "verify")
    code = ("import sys\n"
            "for name in ('dolfinx', 'petsc4py', 'slepc4py', 'mpi4py'):\n"
            "    sys.modules[name] = None\n"
            f"import importlib\nfor m in {modules!r}:\n    importlib.import_module(m)\nprint('ok')\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert run.stdout.strip() == "ok", run.stderr[-2000:]
