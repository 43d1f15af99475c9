"""Reading campaign files: the error they raise, the tables and keys a campaign file may hold (one
schema, checked before any value is read), and `value`: a check of problem/checks.py on a key of a table, its
refusal naming the file and the key; and writing one from its tables (toml_text)."""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

from ancf.assembly import DEFAULT_ELEMENT, ELEMENTS
from meshes.boom_mesh import LEVELS
from problem.boom import ProblemError, read_toml
from problem.checks import names, nearest


class CampaignError(ValueError):
    """A campaign file that cannot be run, with the field that is wrong."""


def merge_keys(*tables: dict) -> dict:
    """One schema of a campaign file from each study's KEYS (table -> its keys; None: any key, checked by
    its reader): the union of the keys of each table."""
    out: dict = {}
    for keys in tables:
        for table, known in keys.items():
            if known is None or out.get(table, ()) is None:
                out[table] = None
            else:
                out[table] = tuple(dict.fromkeys(out.get(table, ()) + tuple(known)))
    return out


def _nearest(word: str, known) -> str:
    close = nearest(word, known)
    return f" (did you mean {close}?)" if close else ""


def check_schema(data: dict, source: str, tables: dict) -> None:
    """Every table and key of a campaign file known to the schema `tables` (merge_keys of the studies' KEYS;
    CampaignError naming file, table and key, with the nearest valid name), every table a table."""
    for table, value in data.items():
        if table not in tables:
            raise CampaignError(f"{source}: unknown table [{table}]{_nearest(table, tables)}; a campaign file has "
                                f"{', '.join(f'[{t}]' for t in tables)}")
        if not isinstance(value, dict):
            raise CampaignError(f"{source}: {table} must be a table ([{table}] with name = value lines), "
                                f"got {value!r}")
        known = tables[table]
        if known is None:
            continue
        for key in value:
            if key not in known:
                raise CampaignError(f"{source}: unknown key {key!r} in [{table}]{_nearest(key, known)}; "
                                    f"[{table}] takes {', '.join(k for k in known)}")


def read_campaign_file(path: Path, tables: dict) -> dict:
    """A campaign file's tables, every table and key known to the schema `tables` (verify.campaign.SCHEMA)."""
    try:
        data = read_toml(path, "campaign file")
    except ProblemError as err:
        raise CampaignError(f"{err} (campaigns are in verify/campaigns/)") from None
    check_schema(data, str(path), tables)
    return data


SLUG = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}")
RESERVED_NAMES = ("cache",)                          # reports/cache is the results cache


def slug(value, source: str, what: str = "[campaign] name") -> str:
    """A name that becomes a folder under reports/: letters, digits, - and _, not a reserved one."""
    if not isinstance(value, str) or not SLUG.fullmatch(value) or value in RESERVED_NAMES:
        raise CampaignError(f"{source}: {what} must be letters, digits, '-' and '_' (at most 64, starting with a "
                            f"letter or digit; not {', '.join(RESERVED_NAMES)}): it names the report's folder "
                            f"reports/<name>/; got {value!r}")
    return value


def text(value, source: str, what: str) -> str:
    if not isinstance(value, str):
        raise CampaignError(f"{source}: {what} must be a string (in quotes), got {value!r}")
    return value


def value(table: dict, key: str, source: str, check, default=None, name: str | None = None):
    """check(table.get(key, default)): a validator of problem/checks.py (or any check raising ProblemError), its
    refusal a CampaignError naming the file and the key (name, "[table] key", default key)."""
    try:
        return check(table.get(key, default))
    except ProblemError as err:
        raise CampaignError(f"{source}: {name or key}: {err}") from None


def element_names(table: dict, key: str, source: str, default=None, name: str | None = None) -> tuple:
    """A non-empty list of element formulations (ancf.assembly.ELEMENTS) without repeats, as a tuple."""
    return value(table, key, source, lambda v: names(v, ELEMENTS, "element formulation"),
                 default if default is not None else [DEFAULT_ELEMENT], name)


def levels(table: dict, key: str, source: str, name: str) -> tuple:
    """A list of mesh level names (meshes/boom_mesh.py LEVELS) without repeats, empty by default."""
    return value(table, key, source, lambda v: names(v, LEVELS, "mesh level", empty=True), [], name)


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _toml_value(v, where: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v) if isinstance(v, int) or math.isfinite(v) else ("nan" if math.isnan(v) else
                                                                       "inf" if v > 0 else "-inf")
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x, where) for x in v) + "]"
    raise TypeError(f"{where}: {type(v).__name__} has no TOML form here")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else json.dumps(key, ensure_ascii=False)


def toml_text(tables: dict) -> str:
    """A campaign file's text from its tables ({table: {key: value or a table of them}}): numbers,
    strings, booleans and lists of them; tomllib reads it back as the same tables."""
    lines: list[str] = []

    def table(path: list[str], keys: dict) -> None:
        lines.append(f"[{'.'.join(_toml_key(p) for p in path)}]")
        lines.extend(f"{_toml_key(k)} = {_toml_value(v, '.'.join(path + [k]))}" for k, v in keys.items()
                     if not isinstance(v, dict))
        for k, v in keys.items():
            if isinstance(v, dict):
                lines.append("")
                table(path + [k], v)

    for name, keys in tables.items():
        if not isinstance(keys, dict):
            raise TypeError(f"{name}: a campaign file's top level holds tables")
        table([name], keys)
        lines.append("")
    return "\n".join(lines)
