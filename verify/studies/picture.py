"""A 3D picture of the deformed solid beside the ANCF centre line (pyvista, off screen).

The solid's displacement field of one static case (rigid-arm supports) is computed on a given level,
the ANCF-FFR solution of the same case with N nodes gives its centre line; both are magnified by the
same factor about the rigid boom at angle phi and drawn in the fixed frame (hinge O at the origin).
"""
from __future__ import annotations

import base64
import math
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from ancf.assembly import assemble, centre_line
from ancf.statics import static_newton
from problem.boom import Boom, boom_record, frame
from problem.checks import flag
from reference.jobs import die_with_parent

from .. import solid_process
from ..cache import code_digest
from ..config import value
from ..page import Figure, Section, figures_html
from ..solid_process import UnitFailed, picture_unit


def solid_displacement(boom: Boom, level: str, angle_deg: float, tip_mass: float, folder: Path,
                       launch: solid_process.Launch = solid_process.SERIAL):
    """(vtk topology, cell types, nodal points in the boom frame, nodal displacements, w) of one case, from a
    solid job (reference/jobs.py "picture"): no dolfinx in the campaign's process."""
    out = picture_unit(boom, level, angle_deg, tip_mass, folder, launch)
    with np.load(folder / out["file"]) as d:
        return d["topology"], d["cell_types"], d["points"], d["u"], out["tip_deflection"]


SIDE = "ancf"           # beside the solid's thread (its own solid solve is one small level)
USES = ()   # the other studies whose results its judge and section need


KEYS = {"quick": ("picture",)}    # [quick] picture = false: a quick run without it (it judges nothing)


def load(data: dict, src: str, quick: bool, fields: dict) -> dict:
    return {"picture": value(data.get("quick", {}), "picture", src, flag, True, "[quick] picture") if quick else True}


def run(c, runner) -> dict:
    """The picture of the case at half the largest angle and the largest tip mass, on the coarsest level;
    a failed drawing (the runner's UnitFailed) is a note, not the campaign's end."""
    if not c.solid_levels or not c.picture:
        return {"render": None}
    boom_inputs = boom_record(c.boom)
    case = (max(c.angles_deg) / 2, max(c.tip_masses))
    inputs = {"boom": boom_inputs, "level": c.solid_levels[0], "case": case, "n": c.gated_nodes}
    try:
        return {"render": runner(f"3D picture ({c.solid_levels[0]} level)", "render", inputs,
                                 code_digest("verify.studies.picture", *solid_process.STATIC_CODE),
                                 lambda: picture(c.boom, c.solid_levels[0], *case, n_nodes=c.gated_nodes,
                                                 launch=c.launch))}
    except UnitFailed as err:               # a drawing that fails is a note of the report, not a gap
        return {"render": {"error": err.message}}


def section(results: dict, verdict: dict, out) -> Section | None:
    render = results.get("render")
    if not render:
        return None
    if "error" in render:
        return Section(facts=[render["error"]])
    figure = Figure("solid_and_ancf_3d.png", base64.b64decode(render["png_base64"]),
                    render["caption"] + " (no paper figure)")
    return Section(markdown=["## The 3D picture", ""], html="<h2>The 3D picture</h2>" + figures_html([figure]),
                   figures=[figure])


def picture(boom: Boom, level: str, angle_deg: float, tip_mass: float, n_nodes: int = 28,
            magnification: float = 20.0, launch: solid_process.Launch = solid_process.SERIAL) -> dict:
    """The figure of one case, as base64 PNG with its caption.

    The solid's field comes from a solid job (a subprocess, as all solid work); the drawing runs in another
    Python process that imports neither dolfinx nor PETSc (`python -m verify.studies.picture`): VTK's software
    OpenGL aborts in a process that has PETSc and MPI loaded.
    """
    phi = math.radians(angle_deg)
    R = frame(phi)
    with tempfile.TemporaryDirectory() as tmp:
        topology, cell_types, X, u, w_solid = solid_displacement(boom, level, angle_deg, tip_mass, Path(tmp), launch)
    O = np.array([0.0, -boom.hinge_offset, 0.0])                   # the hinge in the boom frame
    to_global = lambda p: (p - O) @ R.T

    model = assemble(boom.with_(tip_mass=tip_mass), n_nodes)
    s = static_newton(model, phi)
    e0 = model.reference_coordinates(phi)
    line = centre_line(model, e0 + magnification * (s.e - e0), points_per_element=6)
    r = np.arange(model.n_nodes)[:, None] * 12 + np.arange(3)          # every node's r
    nodes = e0[r] + magnification * (s.e[r] - e0[r])
    line[:, 2] = nodes[:, 2] = boom.width                              # in front of the solid

    with tempfile.TemporaryDirectory() as tmp:
        scene = Path(tmp) / "scene.npz"
        np.savez(scene, topology=topology, cell_types=cell_types, rigid=to_global(X),
                 deformed=to_global(X + magnification * u), u_mm=1e3 * np.linalg.norm(u, axis=1),
                 line=line, nodes=nodes)
        out = Path(tmp) / "picture.png"
        run = subprocess.run([sys.executable, "-m", "verify.studies.picture", str(scene), str(out)],
                             capture_output=True, text=True, timeout=600, cwd=Path(__file__).parents[2])
        if run.returncode != 0 or not out.is_file():
            tail = (run.stderr or run.stdout).strip().splitlines()[-3:]
            raise RuntimeError(f"the 3D picture could not be drawn (exit {run.returncode}): {' | '.join(tail)}")
        png = out.read_bytes()
    caption = (f"Deformed 3D solid ({level} level, colour |u| in mm) and the ANCF-FFR centre line "
               f"(N = {n_nodes}, red, nodes as dots), phi = {angle_deg:g} deg, m = {tip_mass:g} kg, both "
               f"magnified {magnification:g}x; grey: the rigid boom; black dot: the hinge O. Tip deflection: "
               f"solid {1e3 * w_solid:.2f} mm, ANCF {1e3 * s.tip_deflection:.2f} mm.")
    return {"png_base64": base64.b64encode(png).decode(), "caption": caption,
            "level": level, "angle_deg": angle_deg, "tip_mass": tip_mass, "magnification": magnification}


def draw(scene: Path, out: Path, window=(1400, 700)) -> None:
    """Draw a scene saved by `picture` to a PNG, off screen (OSMesa: Debian's libosmesa6)."""
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")
    import pyvista as pv
    pv.OFF_SCREEN = True
    d = np.load(scene)
    grid = pv.UnstructuredGrid(d["topology"], d["cell_types"], d["deformed"])
    grid["|u| (mm)"] = d["u_mm"]
    rigid = pv.UnstructuredGrid(d["topology"], d["cell_types"], d["rigid"])
    p = pv.Plotter(off_screen=True, window_size=window)
    p.add_mesh(rigid.extract_surface(algorithm=None), color="lightgrey", opacity=0.35)
    p.add_mesh(grid.extract_surface(algorithm=None), scalars="|u| (mm)", cmap="viridis",
               scalar_bar_args={"title": "|u| (mm)", "color": "black"})
    p.add_mesh(pv.lines_from_points(d["line"]), color="red", line_width=2)
    p.add_mesh(pv.PolyData(d["nodes"]), color="red", point_size=7, render_points_as_spheres=True)
    p.add_mesh(pv.PolyData(np.zeros((1, 3))), color="black", point_size=12, render_points_as_spheres=True)
    p.set_background("white")
    p.view_xy()
    p.reset_camera()
    p.camera.zoom(1.5)
    p.screenshot(str(out))
    p.close()


def end_with_parent(seconds: float = 0.25) -> None:
    """End this drawing process within `seconds` of the campaign that started it (its parent: a kill -9 of
    the campaign alone leaves it nobody to wait for its picture)."""

    parent = os.getppid()
    die_with_parent()

    def watch():
        while os.getppid() == parent:
            time.sleep(seconds)
        os._exit(1)
    threading.Thread(target=watch, daemon=True).start()


if __name__ == "__main__":
    end_with_parent()
    draw(Path(sys.argv[1]), Path(sys.argv[2]))
