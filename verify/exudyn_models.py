"""Our luffing boom in Exudyn 1.13.6, to compare speed (and w) with ancf/ as whole processes.

    python -m verify.exudyn_models dynamics [--nodes 28] [--dt 0.001] [--t-end 10] [--output W.csv]
                                            [--against OURS.csv] [--element cable2d|beam3d]
    python -m verify.exudyn_models statics [--element cable2d|beam3d]

Elements (--element):
- cable2d, the default: ObjectANCFCable2D in the luffing plane (nodes NodePoint2DSlope1: r, r_x; Euler-
  Bernoulli, cubic along x), EA, EI = E w h^3 / 12, rho A (no rotary inertia).
- beam3d: ObjectANCFBeam, Exudyn's 3D shear-deformable ANCF beam (nodes NodePointSlope23: r, r_y, r_z), with
  EA, GA_y = GA_z = k G A (Cowper's k, G = E / 2: nu = 0 as our element's mu = 0, eq. 18), GJ, EI_y, EI_z,
  rho A, rho I. Its statics agree with ours; its dynamics do not run here: its mass matrix is singular
  (cross-section deformation rates carry no mass) and with Newmark beta = 1/4, gamma = 1/2 (and with
  generalized-alpha at spectral radius 1) Newton needs many iterations a step and diverges within the first
  second of the paper's profile; only a damped generalized-alpha ran, slowly. Gravity is put on its nodes
  (half an element's weight on each): Exudyn 1.13.6's MarkerBodyMass load on ObjectANCFBeam is wrong on
  coarse meshes and converges as 1/n only.
Nodes as ancf.assembly.node_positions, so A2 is a node. Loads: gravity (eq. 25), M_B as a torque on A2's
node (eq. 64), the tip mass (statics only) as its weight at the tip.

Constraints (BENCHMARK.md section 2), all Exudyn coordinate constraints on nodal displacements q:
- the arm (eqs. 30, 31): O = r - H n at A1 is fixed, n the section's height direction (r_y in beam3d,
  r_x turned by +90 deg in cable2d): linear, the same as eqs. 30, 31 while |n| = 1 (to ~1e-6 here);
- beam3d only: A1's r_3 = 0 and r_y3 = 0 (eqs. 32, 33), A2's r_3 = 0 (eq. 36);
- A2 on its pin (eqs. 34, 35): A2's r_1, r_2 with an offset user function of phi(t) (Python).

Dynamics: Newmark beta = 1/4, gamma = 1/2 (Exudyn's implicit solver with useNewmark, index 3), fixed steps,
from the static equilibrium at phi = 0. At each velocity jump of phi(t) (t = 0 and 5 s) the impulse is
solved as ancf.dynamics does (BENCHMARK.md section 4) with Exudyn's own M and C_q; Exudyn then restarts
from its own initial accelerations. Exudyn is imported inside functions only.

How close its w comes to ours (Exudyn's beams are geometrically nonlinear, ours linear unless second
order) is measured by `make benchmark-exudyn`; `dynamics --against OURS.csv` prints it per stage.
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from ancf.assembly import node_positions
from ancf.constraints import Constraints
from problem import luffing
from problem.boom import PAPER, PAPER_ANGLES_DEG, PAPER_NODE_COUNTS, PAPER_TIP_MASSES, Boom, ProblemError, frame
from problem.files import write_text_atomic

from .dynamic_metrics import stage_metrics

VERSION = "1.13.6"
INSTALL = f"pip install exudyn=={VERSION} (or: make benchmark-exudyn)"
ELEMENTS = ("cable2d", "beam3d")
PRINT_TIMES = (0.5, 1.0, 2.5, 5.0, 5.5, 7.5, 10.0)     # s, where `dynamics` prints w(t)


class ExudynMissing(RuntimeError):
    """Exudyn cannot be imported."""


def require_exudyn():
    """The exudyn module, or ExudynMissing saying how to install it."""
    try:
        import exudyn
    except ImportError:
        raise ExudynMissing(f"exudyn is not installed: {INSTALL}") from None
    return exudyn


def beam_section(exu, boom: Boom):
    """exu.BeamSection of the h x w rectangle: [EA, GA_y, GA_z, GJ, EI_y, EI_z], rho A, rho J."""
    if boom.section != "rectangle":
        raise ProblemError(f"the Exudyn models take a rectangular section only, got section = {boom.section!r}")
    E, G, A = boom.youngs_modulus, boom.youngs_modulus / 2.0, boom.area
    h, w = boom.height, boom.width
    I_y, I_z = h * w ** 3 / 12.0, boom.second_moment          # about local y; about local z (in-plane)
    a, b = max(h, w), min(h, w)
    J = a * b ** 3 * (1 / 3 - 0.21 * b / a * (1 - b ** 4 / (12 * a ** 4)))   # torsion constant of a rectangle
    k = boom.cross_section.shear_coefficient(0.0)
    s = exu.BeamSection()
    s.stiffnessMatrix = np.diag([E * A, k * G * A, k * G * A, G * J, E * I_y, E * I_z])
    s.massPerLength = boom.density * A
    s.inertia = boom.density * np.diag([I_y + I_z, I_y, I_z])
    return s


@dataclass
class Model:
    """An assembled Exudyn system of the boom and what we read or drive in it."""

    exu: object
    sc: object                  # the SystemContainer (keeps mbs alive)
    mbs: object
    boom: Boom
    tip: int                    # node numbers
    a2: int
    pin: tuple                  # the constraints of A2's r_1, r_2 (eqs. 34, 35)


def _add_beam(exu, mbs, element: str, boom: Boom, x, R):
    """Nodes and elements of the straight boom at rotation R; the arm's (r, slope, factor) coordinate
    triples (factor q_slope - q_r = 0) and the out-of-plane (node index, coordinate) pairs held at 0."""
    from exudyn import itemInterface as ii
    e_x, e_y, e_z = R[:, 0], R[:, 1], R[:, 2]
    H = boom.hinge_offset
    points = [xi * e_x + H * e_y for xi in x]
    if element == "beam3d":
        nodes = [mbs.AddNode(ii.NodePointSlope23(referenceCoordinates=[*p, *e_y, *e_z])) for p in points]
        section = beam_section(exu, boom)
        for k in range(len(x) - 1):
            mbs.AddObject(ii.ObjectANCFBeam(nodeNumbers=nodes[k:k + 2], length=x[k + 1] - x[k], sectionData=section))
        weights = boom.density * boom.area * boom.gravity * np.diff(x) / 2         # eq. 25 on the nodes
        for node, weight in zip(nodes, np.append(weights, 0.0) + np.insert(weights, 0, 0.0)):
            mbs.AddLoad(ii.LoadForceVector(markerNumber=mbs.AddMarker(ii.MarkerNodePosition(nodeNumber=node)),
                                           loadVector=[0.0, -weight, 0.0]))
        return nodes, ((0, 3, H), (1, 4, H)), ((0, 2), (0, 5), (-2, 2))   # -2: A2, placed by the caller
    nodes = [mbs.AddNode(ii.NodePoint2DSlope1(referenceCoordinates=[p[0], p[1], e_x[0], e_x[1]])) for p in points]
    E, A, rho = boom.youngs_modulus, boom.area, boom.density
    for k in range(len(x) - 1):
        body = mbs.AddObject(ii.ObjectANCFCable2D(nodeNumbers=nodes[k:k + 2], length=x[k + 1] - x[k],
                                                  massPerLength=rho * A, bendingStiffness=E * boom.second_moment,
                                                  axialStiffness=E * A))
        mbs.AddLoad(ii.LoadMassProportional(markerNumber=mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=body)),
                                            loadVector=[0.0, -boom.gravity, 0.0]))                # eq. 25
    return nodes, ((0, 3, -H), (1, 2, H)), ()      # n = (-r_x2, r_x1): O = (r_1 + H r_x2, r_2 - H r_x1)


def build(boom: Boom, n_nodes: int, phi0: float = 0.0, element: str = ELEMENTS[0], tip_weight: bool = True) -> Model:
    """The boom of n_nodes nodes, its reference configuration the rigid, straight boom at phi0, A2 held
    there (`follow` makes it follow phi(t))."""
    exu = require_exudyn()
    from exudyn import itemInterface as ii
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    x, a2 = node_positions(boom, n_nodes)
    nodes, arm, out_of_plane = _add_beam(exu, mbs, element, boom, x, frame(phi0))
    if tip_weight and boom.tip_mass:
        mbs.AddLoad(ii.LoadForceVector(markerNumber=mbs.AddMarker(ii.MarkerNodePosition(nodeNumber=nodes[-1])),
                                       loadVector=[0.0, -boom.tip_mass * boom.gravity, 0.0]))
    mbs.AddLoad(ii.LoadTorqueVector(markerNumber=mbs.AddMarker(ii.MarkerNodeRigid(nodeNumber=nodes[a2])),
                                    loadVector=[0.0, 0.0, boom.bending_moment]))                 # eq. 64

    def coordinate(node, i):
        return mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=nodes[node], coordinate=i))
    ground = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=mbs.AddNode(ii.NodePointGround()), coordinate=0))

    def held(node, i):
        return mbs.AddObject(ii.ObjectConnectorCoordinate(markerNumbers=[ground, coordinate(node, i)]))
    for r, slope, factor in arm:                         # eqs. 30, 31: factor q_slope - q_r = 0
        mbs.AddObject(ii.ObjectConnectorCoordinate(markerNumbers=[coordinate(0, r), coordinate(0, slope)],
                                                   factor1=factor))
    for node, i in out_of_plane:                         # eqs. 32, 33, 36
        held(a2 if node == -2 else node, i)
    pin = tuple(held(a2, i) for i in (0, 1))             # eqs. 34, 35
    mbs.Assemble()
    return Model(exu=exu, sc=sc, mbs=mbs, boom=boom, tip=nodes[-1], a2=nodes[a2], pin=pin)


def settings(exu, dense: bool = False):
    """Quiet simulation settings, nothing written to files; sparse (or dense) linear solver."""
    s = exu.SimulationSettings()
    s.linearSolver.solverType = exu.LinearSolverType.EigenDense if dense else exu.LinearSolverType.EigenSparse
    s.solution.file.write = False
    s.show.computationTime = s.show.statistics = False
    s.timeIntegration.verboseMode = s.staticSolver.verboseMode = 0
    s.staticSolver.newton.relativeTolerance = 1e-7      # the residual's round-off floor is ~1e-8 of the loads
    return s


def tip_deflection(boom: Boom, position, phi: float) -> float:
    """w (section 5): the tip's displacement from the rigid tip R(phi) (L, H, 0), along e_y(phi)."""
    R = frame(phi)
    return float(R[:, 1] @ (np.asarray(position) - (boom.length * R[:, 0] + boom.hinge_offset * R[:, 1])))


# ---- statics ---------------------------------------------------------------------------------------

def static_w(boom: Boom, n_nodes: int, angle_deg: float, element: str = ELEMENTS[0]) -> float:
    """The static tip deflection at angle phi (eq. 37), built straight at phi (Exudyn's beams are
    geometrically nonlinear: no load stepping through the rotation)."""
    phi = math.radians(angle_deg)
    model = build(boom, n_nodes, phi, element)
    model.mbs.SolveStatic(settings(model.exu))
    return tip_deflection(boom, model.mbs.GetNodeOutput(model.tip, model.exu.OutputVariableType.Position), phi)


def statics(element: str = ELEMENTS[0], out=print) -> list[dict]:
    """The 50 cases of the paper's table (N x phi x m), printed in mm as `boomcheck table` does."""
    t0 = time.perf_counter()
    rows = [{"tip_mass": m, "n_nodes": n, "angle_deg": a, "w": static_w(PAPER.with_(tip_mass=m), n, a, element)}
            for m in PAPER_TIP_MASSES for n in PAPER_NODE_COUNTS for a in PAPER_ANGLES_DEG]
    seconds = time.perf_counter() - t0
    out(f"Exudyn {VERSION} tip deflection w (mm), {element} element, SolveStatic")
    for m in PAPER_TIP_MASSES:
        out(f"\ntip mass {m:g} kg\n{'N':>4} " + " ".join(f"{a:>9g} deg" for a in PAPER_ANGLES_DEG))
        for n in PAPER_NODE_COUNTS:
            out(f"{n:4d} " + " ".join(f"{1e3 * r['w']:12.4f} " for r in rows
                                      if r["tip_mass"] == m and r["n_nodes"] == n))
    out(f"\n{len(rows)} cases, {seconds:.3f} s")
    return rows


# ---- dynamics --------------------------------------------------------------------------------------

def impulse(model: Model, pin_rate) -> None:
    """Velocity just after a jump of phi_dot: M dv = C_q^T Lambda, C_q (v + dv) = -C_t (after), with
    Exudyn's M and C_q at the current state (as ancf.dynamics.impulse); written to the initial state."""
    exu, data = model.exu, model.mbs.systemData
    v = np.asarray(data.GetODE2Coordinates_t())
    solver, s = exu.MainSolverStatic(), settings(exu, dense=True)
    solver.InitializeSolver(model.mbs, s)                # reads the initial state: the current one (caller)
    solver.ComputeMassMatrix(model.mbs)
    M = np.asarray(solver.GetSystemMassMatrix())
    solver.ComputeJacobianODE2RHS(model.mbs, scalarFactor_ODE2=0.0, scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0)
    solver.ComputeJacobianAE(model.mbs, scalarFactor_ODE2=1.0, scalarFactor_ODE2_t=0.0, scalarFactor_ODE1=0.0,
                             velocityLevel=False)
    n = M.shape[0]
    J = np.asarray(solver.GetSystemJacobian())[n:, :n]
    solver.FinalizeSolver(model.mbs, s)
    rhs = np.zeros(J.shape[0])                           # -C_t: the pin's velocity, 0 elsewhere
    for obj, value in zip(model.pin, pin_rate):
        rhs[data.GetObjectLTGAE(obj)[0]] = value
    # dv = P z in the range P of M, P^T M P = diag(m): beam3d's M is singular (no mass on the rates of
    # cross-section deformation), and those do not jump; for cable2d P is everything
    m, V = np.linalg.eigh(M)
    keep = m > 1e-12 * m.max()
    JP, m = J @ V[:, keep], m[keep]
    Lam = np.linalg.solve(JP @ (JP.T / m[:, None]), rhs - J @ v)       # C_q (v + dv) = rhs
    data.SetODE2Coordinates_t(v + V[:, keep] @ ((JP.T @ Lam) / m), exu.ConfigurationType.Initial)


def _pin_motion(boom: Boom, profile: luffing.Profile):
    """A2's displacement from its place at phi = 0 (eqs. 34, 35) and its velocity just after t."""
    c = Constraints.of(boom)
    start = c.pin(0.0)

    def offset(t):
        return c.pin(profile(t)[0]) - start

    def rate(t):
        phi, phi_dot, _ = profile(t, after=True)
        return c.pin_radius * phi_dot * np.array([-math.sin(phi + c.pin_angle), math.cos(phi + c.pin_angle)])
    return offset, rate


def _newmark(exu):
    """Settings of Exudyn's implicit solver as the trapezoidal rule: Newmark beta 1/4, gamma 1/2 (eqs. 59,
    60), index 3, fixed steps."""
    s = settings(exu)
    ga = s.timeIntegration.generalizedAlpha
    ga.useNewmark, ga.newmarkBeta, ga.newmarkGamma = True, 0.25, 0.5
    ga.computeInitialAccelerations = True
    s.timeIntegration.adaptiveStep = False
    s.solution.file.writeInitialValues = True       # and the sensors' first row
    return s


def simulate(boom: Boom = PAPER, n_nodes: int = 28, profile: luffing.Profile = luffing.PAPER, dt: float = 1e-3,
             t_end: float = 10.0, element: str = ELEMENTS[0]):
    """(t, phi(t), w(t)) of the luffing run: static start at phi(0), Newmark on each interval between
    velocity jumps (luffing.time_levels), the impulse at each jump."""
    offset, rate = _pin_motion(boom, profile)
    model = build(boom, n_nodes, 0.0, element, tip_weight=False)
    exu, mbs, data = model.exu, model.mbs, model.mbs.systemData
    from exudyn.itemInterface import SensorNode
    sensor = mbs.AddSensor(SensorNode(nodeNumber=model.tip, storeInternal=True, writeToFile=False,
                                      outputVariableType=exu.OutputVariableType.Position))
    mbs.Assemble()
    mbs.SolveStatic(settings(exu))                       # at phi(0) = 0 with A2 held; then A2 follows phi(t):
    for i, obj in enumerate(model.pin):
        mbs.SetObjectParameter(obj, "offsetUserFunction", lambda mbs_, t, item, lOffset, i=i: offset(t)[i])
    s = _newmark(exu)
    times, tips = [], []
    for a, b, count in luffing.time_levels(profile, t_end, dt):
        data.SetODE2Coordinates(data.GetODE2Coordinates(), exu.ConfigurationType.Initial)
        data.SetODE2Coordinates_t(data.GetODE2Coordinates_t(), exu.ConfigurationType.Initial)
        if any(abs(a - j) <= 1e-12 for j in profile.jumps):
            impulse(model, rate(a))
        s.timeIntegration.startTime, s.timeIntegration.endTime, s.timeIntegration.numberOfSteps = a, b, count
        s.solution.sensors.writePeriod = (b - a) / count
        mbs.SolveDynamic(s)
        stored = mbs.GetSensorStoredData(sensor)[1 if times else 0:]   # a restart repeats its first level
        times.append(stored[:, 0])
        tips.append(stored[:, 1:4])
    t, tip = np.concatenate(times), np.concatenate(tips)
    phi = np.array([profile(ti)[0] for ti in t])
    return t, phi, np.array([tip_deflection(boom, r, p) for r, p in zip(tip, phi)])


def read_w(path):
    """(t, w) from a CSV with columns t, phi, w (ancf.dynamics --output, or ours)."""
    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return np.array([float(r["t"]) for r in rows]), np.array([float(r["w"]) for r in rows])


def agreement(t, w, path, out=print) -> list[dict]:
    """Stage by stage (verify.dynamic_metrics), this w(t) against the w(t) of the CSV file."""
    t_ref, w_ref = read_w(path)
    rows = stage_metrics(t, w, t_ref, w_ref, reference_frequency=None)
    out(f"against {path} (swing {1e3 * rows[0]['swing_ref']:.2f} mm), per stage: max |dw| (mm, % of the swing), "
        "after the best time shift (% of the swing), amplitude (%), frequency (Hz)")
    for r in rows:
        f = f"{r['frequency']:.4f} against {r['frequency_ref']:.4f}" if r["frequency"] and r["frequency_ref"] else "-"
        out(f"  {r['stage']:>9}: {1e3 * r['max_abs_error']:7.3f} ({100 * r['max_error_swing']:5.2f} %), shifted by "
            f"{1e3 * r['aligned_shift_s']:6.1f} ms {100 * r['aligned_error_swing']:5.2f} %, amplitude "
            f"{100 * r['amplitude_error']:+6.2f} %, f {f}")
    return rows


def write_csv(path, t, phi, w, header: str) -> None:
    lines = [f"# {header}", "t,phi,w"] + [f"{a:.9g},{b:.12g},{c:.12e}" for a, b, c in zip(t, phi, w)]
    write_text_atomic(path, "\n".join(lines) + "\n")


def dynamics(args, out=print) -> None:
    t0 = time.perf_counter()
    profile = luffing.PROFILES[args.profile]
    t, phi, w = simulate(PAPER, args.nodes, profile, args.dt, args.t_end, args.element)
    seconds = time.perf_counter() - t0
    header = (f"Exudyn {VERSION}, {args.element}, N = {args.nodes}, profile {args.profile}, dt = {args.dt:g} s, "
              "Newmark beta 1/4 gamma 1/2")
    out(header)
    shown = [ti for ti in PRINT_TIMES if ti < t[-1]] + [t[-1]]
    out("w(t), mm: " + ", ".join(f"{ti:g} s {1e3 * np.interp(ti, t, w):.3f}" for ti in shown))
    if args.output:
        write_csv(args.output, t, phi, w, header)
        out(f"{args.output}: {t.size} rows, {seconds:.2f} s")
    else:
        out(f"{t.size} time levels, {seconds:.2f} s")
    if args.against:
        agreement(t, w, args.against, out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m verify.exudyn_models", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name in ("dynamics", "statics"):
        p = sub.add_parser(name)
        p.add_argument("--element", choices=ELEMENTS, default=ELEMENTS[0])
    p = sub.choices["dynamics"]
    p.add_argument("--nodes", type=int, default=28)
    p.add_argument("--profile", choices=sorted(luffing.PROFILES), default="paper")
    p.add_argument("--dt", type=float, default=1e-3, help="s")
    p.add_argument("--t-end", type=float, default=10.0, help="s")
    p.add_argument("--output", help="CSV file for w(t) (t, phi, w)")
    p.add_argument("--against", help="a w(t) CSV to compare with (python -m ancf --output)")
    args = parser.parse_args(argv)
    try:
        solver_error = require_exudyn().SolverError
    except ExudynMissing as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        statics(args.element) if args.command == "statics" else dynamics(args)
    except solver_error as err:
        print(f"error: Exudyn's solver failed ({err}); see the module's doc on the {args.element} element",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
