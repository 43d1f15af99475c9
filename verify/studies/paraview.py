"""ParaView files of a campaign, under reports/<name>/paraview/ beside the report.

- The 3D solid, per static case on the finest of the campaign's solid levels: displacement (m) and
  von Mises stress (Pa) at the cells' vertices, written by that level's static unit (verify/studies/
  static.py calls `solid_unit`) from the five unit solutions it solves anyway (reference/fields.py):
  its files live in <cache>/paraview/<key>/, and they are written into the report as XDMF, float32 and
  compressed (`slim_solid`).
- ANCF-FFR, the same cases at N = gated_nodes: the centre line (eq. 10, 8 points per element) as a
  VTK polyline (.vtu, meshio) in the solid's boom frame (x along the neutral axis from A1, y along
  the height), with its displacement from the rigid boom as point data, so that both open in one view
  and Warp By Vector magnifies both alike.
- ANCF-FFR, per dynamic run that keeps its shape (verify/ancf_cases.py keeps_shape, SHAPE_EVERY): the centre line
  through the nodes as a time series (an XDMF temporal collection, its HDF5 compressed: verify/xdmf.py,
  a frame every FRAME_SECONDS) in the fixed frame (hinge O at the origin), the points where the boom
  is, with "deflection" from the rigid boom at phi(t) as point data (Warp By Vector on it magnifies
  the deflection alone).

`collect` runs in the campaign (results["paraview"]); `write` writes the files from the results and
the cached solid files, numpy and meshio only, and returns what it wrote for the report's list.
"""
from __future__ import annotations

import html
import math
import re
from pathlib import Path

import numpy as np

from ancf.assembly import assemble, centre_line
from ancf.statics import static_newton
from problem import luffing
from problem.boom import Boom, boom_from_dict, frame
from problem.checks import flag
from problem.files import atomic_directory, file_digest

from .. import solid_process, xdmf
from ..ancf_cases import shape_of
from ..cache import case_key, code_digest
from ..config import value
from ..page import Section, md_section_html

# behind the finest level's static unit when it writes the fields (verify.cache.code_digest)
FIELDS_CODE = (*solid_process.STATIC_CODE, "reference.fields")
POINTS_PER_ELEMENT = 8


def to_boom_frame(r: np.ndarray, boom: Boom, phi: float) -> np.ndarray:
    """Fixed-frame points (hinge O at the origin) in the boom frame of the solid (A1 at the origin)."""
    return r @ frame(phi) + np.array([0.0, -boom.hinge_offset, 0.0])


def ancf_static_lines(boom: Boom, cases, n_nodes: int, element: str = "paper") -> list[dict]:
    """The centre line of every (angle_deg, tip_mass) at N nodes, deformed and rigid, boom frame (m)."""
    lines = []
    for a, m in cases:
        model = assemble(boom.with_(tip_mass=m), n_nodes, element)
        phi = math.radians(a)
        s = static_newton(model, phi)
        deformed = to_boom_frame(centre_line(model, s.e, POINTS_PER_ELEMENT), boom, phi)
        rigid = to_boom_frame(centre_line(model, model.reference_coordinates(phi), POINTS_PER_ELEMENT), boom, phi)
        lines.append({"angle_deg": a, "tip_mass": m, "n_nodes": n_nodes, "w": s.tip_deflection,
                      "points": np.round(deformed, 12).tolist(), "rigid": np.round(rigid, 12).tolist()})
    return lines


SIDE = "solid"          # its solid unit runs in the solid's thread
USES = ("static",)   # the studies whose results it reads: its files are the static solid's fields


KEYS = {"campaign": ("paraview",), "quick": ("paraview",)}


def load(data: dict, src: str, quick: bool, fields: dict) -> dict:
    """[campaign] paraview (default on) or, in a quick run, [quick] paraview (default off)."""
    table, default = ("quick", False) if quick else ("campaign", True)
    return {"paraview": value(data.get(table, {}), "paraview", src, flag, default, f"[{table}] paraview")}


def run(c, runner) -> dict:
    return {"paraview": collect(c, runner) if c.paraview else None}


def section(results: dict, verdict: dict, out: Path) -> Section | None:
    """The ParaView files written into out/paraview and their list (each tied to the report's numbers)."""
    listing, notes = write(results, Path(out) / "paraview")
    if not listing and not notes:
        return None
    md = (["## ParaView files", ""] + paraview_lines(listing) + [""] + notes) if listing else []
    return Section(markdown=md, html=paraview_html(listing, notes))


def paraview_lines(listing, folder="paraview") -> list[str]:
    """Markdown rows of the ParaView files, with the numbers that tie each one to the report."""
    lines = ["| file | model | angle (deg) | tip mass (kg) | tip deflection w (mm) | contents |",
             "|---|---|---|---|---|---|"]
    for f in listing:
        lines.append(f"| {folder}/{f['file']} | {f['model']} | "
                     f"{'' if f['angle_deg'] is None else format(f['angle_deg'], 'g')} "
                     f"| {f['tip_mass']:g} | {1e3 * f['w']:.4f}{' (at the end)' if f['angle_deg'] is None else ''} "
                     f"| {f['what']}"
                     + (f"; largest von Mises stress {f['von_mises_max'] / 1e6:.2f} MPa"
                        + (f" ({f['von_mises_max_vertices'] / 1e6:.2f} MPa at the cells' vertices, "
                           "which the file holds)" if 'von_mises_max_vertices' in f else "")
                        if 'von_mises_max' in f else "")
                     + " |")
    return lines


def paraview_html(listing, notes=(), folder="paraview") -> str:
    if not listing:
        return "".join(f"<h2>ParaView files</h2><p>{html.escape(n)}</p>" for n in notes[:1])
    lines = paraview_lines(listing, folder) + ([""] + list(notes) if notes else [])
    return ("<h2>ParaView files</h2><p>" + html.escape(
        f"In {folder}/ beside this page. Open the .xdmf (Xdmf3 reader), .vtu and .pvd files in ParaView; "
        "the solid and the static ANCF lines share the boom frame (x along the neutral axis from A1, y along "
        "the height): Warp By Vector with the same factor on both overlays them; the solid's half model "
        "(z >= 0) shows whole with Reflect (plane Z). The dynamic series are in the fixed frame, hinge O at "
        "the origin.") + "</p>" + md_section_html(lines))


def fields_level(c) -> str | None:
    """The solid level whose static unit writes the ParaView fields: the finest, the one the extrapolation
    leans on; None without ParaView files or without a solid level."""
    return c.solid_levels[-1] if c.paraview and c.solid_levels else None


def solid_unit(c, runner, level: str, inputs: dict) -> dict:
    """The static unit of the finest solid level (verify/studies/static.py) with the ParaView fields of
    every static case, which its job writes from its unit solutions into <cache>/paraview/<key>/: a
    temporary folder moved into place whole under the runner's lock on the key, each file's size and
    digest recorded in record["fields"] (`_complete`). Computed again if the record outlived its files."""
    cases = [[float(a), float(m)] for a, m in c.cases()]
    inputs = {**inputs, "field_cases": cases}
    code = code_digest(*FIELDS_CODE)
    label = f"solid {level} ({c.support}) with the ParaView fields of {len(cases)} case{'s' if len(cases) != 1 else ''}"

    def unit(kind, unit_inputs, what):
        folder = Path(runner.cache.directory) / "paraview" / case_key(kind, unit_inputs, code)

        def compute():
            with atomic_directory(folder) as tmp:
                record = solid_process.static_units(c.boom, level, c.support, c.launch, field_cases=cases,
                                                    directory=tmp)
                for f in record["fields"]["files"]:
                    p = tmp / f["file"]
                    f["contents"] = {p.name: {"bytes": p.stat().st_size, "sha256": file_digest(p)}}
            record["fields"]["directory"] = str(folder)
            return record
        return runner(what, kind, unit_inputs, code, compute)

    record = unit("solid-units", inputs, label)
    if not _complete(record.get("fields") or {}):
        record = unit("solid-units-rewrite", {**inputs, "missing": case_key("solid-units", inputs, code)},
                      label + ", files missing")
    return record


def collect(c, runner) -> dict | None:
    """The ParaView part of a campaign's results (None without a solid level): the level whose static unit
    wrote the solid's fields (`solid_unit`) and the ANCF lines."""
    if fields_level(c) is None:
        return None
    return {"solid_level": fields_level(c), "ancf_static": ancf_static_lines(c.boom, c.cases(), c.gated_nodes,
                                                                               c.element)}


def slim_solid(source: Path, target: Path) -> float:
    """The solid's fields at the cells' vertices (reference/fields.py's .npz) as ParaView opens them fast
    and small: XDMF on 8-node hexahedra, float32, compressed (verify/xdmf.py): what the eye sees of the
    fine mesh, and the tip point (a vertex) exact to float32. Returns the largest von Mises stress at the
    vertices (the file's; the solid's own largest, over all 27 nodes of a cell, is at least that)."""
    with np.load(source, allow_pickle=False) as f:
        points, cells = f["points"], f["hexahedra"]
        data = {name: f[name] for name in ("displacement", "von_mises_stress")}
    xdmf.write(target, "hexahedron", cells, points, data)
    return float(data["von_mises_stress"].max())


def solid_fields(results: dict) -> dict:
    """The summary of the solid's ParaView files in the results: the "fields" of the static unit that wrote
    them (`solid_unit`), {} if none did."""
    level = (results.get("paraview") or {}).get("solid_level")
    return ((results.get("solid_levels") or {}).get(level) or {}).get("fields") or {}


def _complete(record: dict) -> bool:
    """Every file the record names is in its folder with the size and digest recorded when written."""
    folder = Path(str(record.get("directory", "")))
    files = record.get("files")
    if not isinstance(files, list) or not files or folder.parent.name != "paraview" or not re.fullmatch(
            r"solid-units(-rewrite)?-[0-9a-f]{20}", folder.name):
        return False
    for f in files:
        contents = f.get("contents") if isinstance(f, dict) else None
        if not isinstance(contents, dict) or set(contents) != {_plain_name(f["file"])}:
            return False
        for name, want in contents.items():
            path = folder / _plain_name(name)
            if (not path.is_file() or path.stat().st_size != want.get("bytes")
                    or file_digest(path) != want.get("sha256")):
                return False
    return True


def _plain_name(name) -> str:
    """A file name without a folder (stored results are a stranger's: no '../', no '/tmp/x')."""
    if not isinstance(name, str) or not name or Path(name).name != name or name.startswith("."):
        raise ValueError(f"a ParaView file name in the results, {name!r}, is not a plain file name")
    return name


def _segments(n: int) -> np.ndarray:
    return np.column_stack([np.arange(n - 1), np.arange(1, n)])


def write(results: dict, out: Path) -> tuple[list[dict], list[str]]:
    """Write the campaign's ParaView files into out: one entry (file, what, and its numbers) per file,
    and a sentence for each part that could not be written."""
    pv = results.get("paraview")
    if not pv:
        return [], []
    try:
        import meshio  # noqa: F401 (the writers below import it too)
    except ImportError:
        return [], ["ParaView files not written: meshio is not installed (Debian: python3-meshio)."]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    listing, notes = [], []
    solid = solid_fields(results)
    for f in solid.get("files", []):               # a stored name is a stranger's: refused, not followed
        _plain_name(f["file"])
    if not _complete(solid):
        notes.append(f"The solid's ParaView files are no longer in {solid.get('directory')} (the results cache): "
                     "rerun the campaign to write them again.")
    else:
        for f in solid["files"]:
            name = _plain_name(f["file"])
            report_name = Path(name).with_suffix(".xdmf").name
            try:
                vertex_max = slim_solid(Path(solid["directory"]) / name, out / report_name)
            except (KeyError, ValueError, OSError) as err:      # the digest matched, the contents do not
                notes.append(f"The solid's ParaView file {name} in {solid.get('directory')} (the results cache) "
                             f"cannot be read ({err}): rerun the campaign to write it again.")
                continue
            listing.append({"file": report_name, "model": f"3D solid, {solid['level']} level"
                            + (" (symmetric half z >= 0)" if solid.get("half") else ""),
                            "angle_deg": f["angle_deg"], "tip_mass": f["tip_mass"], "w": f["w"],
                            "what": "displacement u (m), von Mises stress (Pa); boom frame",
                            "von_mises_max": f["von_mises_max"], "von_mises_max_vertices": vertex_max})
    for line in pv["ancf_static"]:
        points, rigid = np.asarray(line["points"]), np.asarray(line["rigid"])
        name = f"ancf_N{line['n_nodes']}_phi{line['angle_deg']:g}_m{line['tip_mass']:g}.vtu"
        meshio.write(out / name, meshio.Mesh(points, [("line", _segments(len(points)))],
                                             point_data={"displacement": points - rigid}))
        listing.append({"file": name, "model": f"ANCF-FFR N = {line['n_nodes']}", "angle_deg": line["angle_deg"],
                        "tip_mass": line["tip_mass"], "w": line["w"],
                        "what": "centre line (polyline), displacement (m); boom frame"})
    dyn = results.get("dynamic") or {}
    boom = boom_from_dict(results["campaign"]["boom"])
    for run in (dyn.get("runs", {}).get("ancf", [])):
        if "shape" not in run:
            continue
        listing.append(write_dynamic(run, boom, out))
    return listing, notes


# The dynamic series keep a frame every FRAME_SECONDS of the run (of the SHAPE_EVERY levels recorded): 12
# frames a period of the first mode (2 Hz), which ParaView's animation shows as a continuous motion.
FRAME_SECONDS = 0.04


def write_dynamic(run: dict, boom: Boom, out: Path) -> dict:
    """The time series of one dynamic run's centre line (through its nodes), fixed frame: one XDMF
    temporal collection with its HDF5 file (verify/xdmf.py: float32, compressed), a frame every
    FRAME_SECONDS."""
    t, r, d = shape_of(run, boom)                                             # (frames,), (frames, N, 3) twice
    profile = luffing.PROFILES[run["profile"]]
    stem = f"ancf_dynamic_{run['profile']}_m{run['tip_mass']:g}_N{run['n_nodes']}"
    every = max(1, int(round(FRAME_SECONDS / (t[1] - t[0])))) if len(t) > 1 else 1
    keep = list(range(0, len(t), every)) + ([len(t) - 1] if (len(t) - 1) % every else [])
    t, r, d = t[keep], r[keep], d[keep]
    xdmf.write(out / f"{stem}.xdmf", "line", _segments(r.shape[1]), r, {"deflection": d}, times=t)
    w_end = float(frame(profile(t[-1])[0])[:, 1] @ d[-1, -1])                 # the tip is the last node
    return {"file": f"{stem}.xdmf", "model": f"ANCF-FFR N = {run['n_nodes']}, {run['profile']} profile",
            "tip_mass": run["tip_mass"], "angle_deg": None, "w": w_end,
            "what": f"centre line time series, {len(t)} times {t[0]:g}-{t[-1]:g} s (.h5 beside it), "
                    "positions and the deflection from the rigid boom at phi(t) (m); fixed frame, hinge O at 0"}
