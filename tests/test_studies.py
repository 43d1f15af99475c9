"""verify/studies/: every study has the one interface, and the campaign, the verdict and the report reach
the studies only through the list STUDIES (adding a study touches one new file and one list)."""
import ast
import inspect
from pathlib import Path

from verify.studies import STUDIES

VERIFY = Path(__file__).resolve().parents[1] / "verify"


def test_every_study_has_the_interface():
    for study in STUDIES:
        name = study.__name__
        assert study.SIDE in ("solid", "ancf"), name
        assert isinstance(study.KEYS, dict), name            # its tables and keys: the file's schema
        for function, params in (("load", ["data", "src", "quick", "fields"]), ("run", ["c", "runner"]),
                                 ("section", ["results", "verdict", "out"])):
            assert list(inspect.signature(getattr(study, function)).parameters) == params, (name, function)
        if getattr(study, "KEY", None):
            assert list(inspect.signature(study.judge).parameters) == ["results"], name
            assert callable(study.headline), name


def test_the_schema_is_the_union_of_the_studies_keys():
    from verify.campaign import SCHEMA
    for study in STUDIES:
        for table, keys in study.KEYS.items():
            assert SCHEMA[table] is None if keys is None else set(keys) <= set(SCHEMA[table]), (study.__name__, table)
    assert set(SCHEMA) == {t for s in STUDIES for t in s.KEYS}


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = ("." * node.level) + (node.module or "")
            names |= {f"{base}.{a.name}" if not node.module else base for a in node.names}
            names |= {f"{base}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
    return names


def test_the_loop_names_no_study():
    for shell in ("campaign.py", "verdict.py", "report.py"):
        used = _imports(VERIFY / shell)
        named = {n for n in used if "studies." in n and not n.endswith(("studies.STUDIES", "studies.study_name"))}
        assert not named, (shell, named)
        assert any(n.endswith("studies.STUDIES") or n.endswith("studies") for n in used), shell
