"""Reading campaign files: the error they raise, the tables and keys a campaign file may hold (one
schema, checked before any value is read), and the checks their values share."""
from __future__ import annotations

import difflib
import math
import re
from pathlib import Path

from problem.boom import ProblemError, read_toml


class CampaignError(ValueError):
    """A campaign file that cannot be run, with the field that is wrong."""


def merge_keys(*tables: dict) -> dict:
    """One schema of a campaign file from each study's KEYS (table -> its keys; None: any key, checked by
    its reader): the union of the keys of each table."""
    out: dict = {}
    for keys in tables:
        for table, names in keys.items():
            if names is None or out.get(table, ()) is None:
                out[table] = None
            else:
                out[table] = tuple(dict.fromkeys(out.get(table, ()) + tuple(names)))
    return out


def _nearest(word: str, known) -> str:
    close = difflib.get_close_matches(word, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]}?)" if close else ""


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


def fraction(table: dict, key: str, source: str, default: float, what: str) -> float:
    """A number in (0, 1) (tolerances, error targets)."""
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and 0 < value < 1):
        raise CampaignError(f"{source}: {what}.{key} must be a fraction in (0, 1), got {value!r}")
    return float(value)


def numbers(table: dict, key: str, source: str, kind=float, default=None, name: str | None = None) -> tuple:
    """A non-empty list of finite numbers of one kind without repeats (an int list takes no 4.5 and no
    true; a float list no "abc"), as a tuple."""
    value = table.get(key, default)
    name = name or key
    if not isinstance(value, list) or not value:
        raise CampaignError(f"{source}: {name} must be a non-empty list of numbers, got {value!r}")
    if (any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)
            or (kind is int and not all(isinstance(v, int) for v in value))):
        raise CampaignError(f"{source}: {name} must be a list of {kind.__name__}s, got {value!r}")
    if not all(math.isfinite(v) for v in value):
        raise CampaignError(f"{source}: {name} must be finite numbers, got {value!r}")
    if len(set(value)) < len(value):
        raise CampaignError(f"{source}: {name} lists a value twice, got {value!r}: each case is run once")
    return tuple(kind(v) for v in value)


def element_names(table: dict, key: str, source: str, default=None, name: str | None = None) -> tuple:
    """A non-empty list of element formulations (ancf.assembly.ELEMENTS) without repeats, as a tuple."""
    from ancf.assembly import DEFAULT_ELEMENT, ELEMENTS
    value = table.get(key, default if default is not None else [DEFAULT_ELEMENT])
    name = name or key
    if (not isinstance(value, list) or not value or any(not isinstance(v, str) or v not in ELEMENTS for v in value)
            or len(set(value)) < len(value)):
        raise CampaignError(f"{source}: {name} must be a non-empty list of element formulations without repeats, "
                            f"of {', '.join(ELEMENTS)}; got {value!r}")
    return tuple(value)


def levels(table: dict, key: str, source: str) -> tuple:
    """A list of mesh level names (meshes/boom_mesh.py LEVELS) without repeats, checked."""
    from meshes.boom_mesh import LEVELS
    value = table.get(key, [])
    if not isinstance(value, list) or any(not isinstance(v, str) for v in value) or len(set(value)) < len(value):
        raise CampaignError(f"{source}: [reference] {key} must be a list of mesh level names without repeats, "
                            f"got {value!r}")
    for level in value:
        if level not in LEVELS:
            raise CampaignError(f"{source}: unknown mesh level {level!r}; levels are {', '.join(LEVELS)}")
    return tuple(value)
