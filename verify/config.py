"""Reading campaign files: the error they raise and the checks their tables share."""
from __future__ import annotations

from pathlib import Path

from ancf.problem import ProblemError, read_toml


class CampaignError(ValueError):
    """A campaign file that cannot be run, with the field that is wrong."""


def read_campaign_file(path: Path) -> dict:
    try:
        return read_toml(path, "campaign file")
    except ProblemError as err:
        raise CampaignError(f"{err} (campaigns are in verify/campaigns/)") from None


def numbers(table: dict, key: str, source: str, kind=float, default=None, name: str | None = None) -> tuple:
    """A non-empty list of numbers of one kind (an int list takes no 4.5 and no true), as a tuple."""
    value = table.get(key, default)
    name = name or key
    if not isinstance(value, list) or not value:
        raise CampaignError(f"{source}: {name} must be a non-empty list of numbers, got {value!r}")
    try:
        if kind is int and not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
            raise TypeError
        return tuple(kind(v) for v in value)
    except (TypeError, ValueError):
        raise CampaignError(f"{source}: {name} must be a list of {kind.__name__}s, got {value!r}") from None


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
