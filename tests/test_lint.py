"""The linter (ruff, configured in pyproject.toml) over the whole tree: unused imports and names,
undefined names, lines beyond the chosen length."""
import functools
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


# --- Function-level imports only where they keep a light command light (issue 36) -------------------------------
# An import inside a function must defer something heavy that its module does not load already: a package of HEAVY,
# or a module of this project that loads one at module level. Besides: a command module (__main__.py: each
# subcommand imports what it runs), a package's __getattr__ (its public API on first use), and in LIGHT_PATH, the
# packages of the light commands (python -m ancf, boomcheck table: their start-up is measured), the standard
# library's modules that only a build or an error message needs.
HEAVY = {"dolfinx", "petsc4py", "slepc4py", "mpi4py", "basix", "ufl", "ffcx", "gmsh", "meshio", "scipy", "dask",
         "distributed", "matplotlib", "pyvista", "vtk", "h5py", "exudyn", "PIL"}
PACKAGES = ("problem", "ancf", "reference", "meshes", "verify")
LIGHT_PATH = ("ancf", "problem")


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _targets(path: Path, node) -> list[str]:
    """The modules an import statement names (a from-import: the module and module.name for each name)."""
    import ast
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    package = _module_name(path) if path.name == "__init__.py" else _module_name(path).rpartition(".")[0]
    base = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1]) if node.level else ""
    module = ".".join(x for x in (base, node.module or "") if x)
    return [module] + [f"{module}.{a.name}" for a in node.names]


def _project_modules() -> dict:
    return {_module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py") if "cache" not in p.parts}


@functools.lru_cache(maxsize=None)
def _module_level_imports(path: Path) -> tuple[str, ...]:
    import ast
    names = []

    def visit(nodes):
        for n in nodes:
            if isinstance(n, (ast.Import, ast.ImportFrom)):
                names.extend(_targets(path, n))
            elif isinstance(n, (ast.If, ast.Try, ast.With)):
                for block in (n.body, getattr(n, "orelse", []), getattr(n, "finalbody", []),
                              *[h.body for h in getattr(n, "handlers", [])]):
                    visit(block)
    visit(ast.parse(path.read_text()).body)
    return tuple(names)


def _loaded(module: str, modules: dict, seen: set) -> set:
    """Every module that importing `module` loads, by module-level imports (this project's followed)."""
    parts = module.split(".")
    for i in range(1, len(parts) + 1):
        name = ".".join(parts[:i])
        if name not in seen:
            seen.add(name)
            if name in modules:
                for target in _module_level_imports(modules[name]):
                    _loaded(target, modules, seen)
    return seen


def test_function_level_imports_defer_something_heavy():
    import ast
    modules, found = _project_modules(), []

    @functools.lru_cache(maxsize=None)
    def heavy(module: str) -> bool:
        return any(x.split(".")[0] in HEAVY for x in _loaded(module, modules, set()))

    for name, path in sorted(modules.items()):
        loaded = _loaded(name, modules, set())
        for fn in ast.walk(ast.parse(path.read_text())):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if not isinstance(node, (ast.Import, ast.ImportFrom)):
                    continue
                targets = _targets(path, node)
                deferred = [t for t in targets if t not in loaded]
                if (path.name == "__main__.py" or (path.name == "__init__.py" and fn.name == "__getattr__")
                        or any(heavy(t) for t in deferred)
                        or (name.split(".")[0] in LIGHT_PATH and targets[0].split(".")[0] not in PACKAGES)):
                    continue
                found.append(f"{path.relative_to(ROOT)}:{node.lineno} in {fn.name}: {targets[0]}")
    assert not found, "import these at module level:\n" + "\n".join(found)
