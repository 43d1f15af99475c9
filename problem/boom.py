"""The luffing boom as one typed description: geometry, material, supports, loads.

The defaults are the paper's case (Han, Liu, Yang, Zhang, Mechanika 24(5), 2018), as fixed in
shared/BENCHMARK.md section 1. Every model of the project (ANCF-FFR, the 3D solid, beam theory)
reads its data from a `Boom`, so that they all solve the same problem.

A variant is read from a TOML file with `load_boom(path)`:

    [boom]
    length = 7.791          # m, neutral axis A1 to tip
    tip_mass = 50.0         # kg
    section = "box"         # a welded hollow box (problem/section.py); "rectangle", the paper's, by default
    web_thickness = 0.006   # m, the two walls parallel to the bending plane
    flange_thickness = 0.01 # m, the two walls normal to the height

Every value is checked; a bad one raises `ProblemError` naming the field and what is allowed.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from problem.section import SHAPES, Section


class ProblemError(ValueError):
    """A problem description that cannot be solved, with the field that is wrong."""


# What an ANCF-FFR model of a Boom needs (check_solvable), stated once. Magnitudes: no boom lies outside these windows
# by less than orders
# of magnitude, and within them the entries of M, K and the loads (products of up to five fields, eqs.
# 12, 21, 25, 29) stay far inside float64's range, away from overflow and underflow.
MAGNITUDES = {                       # field: (smallest, largest, unit); zero is allowed where a field may be 0
    "length": (1e-6, 1e6, "m"), "height": (1e-6, 1e6, "m"), "width": (1e-6, 1e6, "m"),
    "hinge_offset": (1e-6, 1e6, "m"), "pin_distance": (1e-6, 1e6, "m"),
    "youngs_modulus": (1e3, 1e15, "Pa"), "density": (1e-3, 1e6, "kg/m^3"),
    "gravity": (0.0, 1e4, "m/s^2"), "tip_mass": (0.0, 1e12, "kg"), "bending_moment": (0.0, 1e15, "N m"),
    "web_thickness": (1e-6, 1e6, "m"), "flange_thickness": (1e-6, 1e6, "m"),
}
# Ratios: K's condition. The section's bending stiffness against the through-thickness stiffness of
# the gradient coordinates r_y, r_z falls as (h / L)^4 (eqs. 13-21): at L/h = 1000 it is 1e-12 and
# leaves w about four of float64's sixteen digits; a deeper section than L/2 is not a beam.
MAX_SLENDERNESS = 1000.0             # L/h and L/w
MIN_SLENDERNESS = 2.0
# The arm (eqs. 30, 31): its Jacobian rows scale with H, the others with 1 and L; an arm longer than
# the boom is not a hinge offset. The pin: the shortest element over the longest (node placement,
# BENCHMARK.md section 3) is at least min(|A1A2|, L - |A1A2|) / L.
HINGE_RATIO = (1e-6, 1.0)            # H / L
MIN_PIN_RATIO = 1e-3                 # |A1A2| / L and (L - |A1A2|) / L


@dataclass(frozen=True)
class Boom:
    """The boom of BENCHMARK.md section 1 (SI units throughout)."""

    length: float = 7.791             # L, m: neutral axis from A1 to the tip
    height: float = 0.1               # h, m: section along the local y axis
    width: float = 0.1                # w, m: section along the local z axis
    youngs_modulus: float = 2.1e11    # E, Pa
    density: float = 7850.0           # rho, kg/m^3
    poisson_ratio: float = 0.3        # nu of the 3D reference; the paper's element uses mu = 0 (eq. 18),
                                      # the assumed-shear element nu in its shear modulus only
    gravity: float = 9.81             # g, m/s^2, along -r2
    hinge_offset: float = 0.295       # H = |O A1|, m (eq. 63)
    pin_distance: float = 1.791       # |A1 A2|, m: hinge to luffing-cylinder pin (paper's Fig. 3)
    bending_moment: float = 1000.0    # M_B at the section of A2, N m, counter-clockwise about +r3 (eq. 64)
    tip_mass: float = 0.0             # m, kg, lumped at the neutral-axis endpoint
    section: str = "rectangle"        # the cross-section's shape, SHAPES: the solid h x w, or a hollow box
    web_thickness: float = 0.0        # t_w, m, box only: the two walls parallel to the bending plane
    flange_thickness: float = 0.0     # t_f, m, box only: the two walls normal to y

    def __post_init__(self):
        if self.section not in SHAPES:
            raise ProblemError(f"section must be one of {', '.join(repr(s) for s in SHAPES)}, got {self.section!r}")
        for f in fields(self):
            if f.name == "section":
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ProblemError(f"{f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ProblemError(f"{f.name} must be a finite number, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        positive = ("length", "height", "width", "youngs_modulus", "density",
                    "hinge_offset", "pin_distance")
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ProblemError(f"{name} must be positive, got {getattr(self, name)!r}")
        for name in ("gravity", "tip_mass"):
            if getattr(self, name) < 0.0:
                raise ProblemError(f"{name} must be zero or positive, got {getattr(self, name)!r}")
        if not -1.0 < self.poisson_ratio < 0.5:
            raise ProblemError(f"poisson_ratio must lie in (-1, 0.5), got {self.poisson_ratio!r}")
        if self.pin_distance >= self.length:
            raise ProblemError(
                f"pin_distance ({self.pin_distance} m) must be shorter than length ({self.length} m): "
                "A2 lies between the hinge end A1 and the tip")
        self._check_walls()

    def _check_walls(self):
        walls = ("web_thickness", "flange_thickness")
        if self.section == "rectangle":
            given = [name for name in walls if getattr(self, name) != 0.0]
            if given:
                raise ProblemError(f"{given[0]} applies to section = \"box\" only; set section = \"box\" "
                                   "or leave the wall thicknesses out")
            return
        for name in walls:
            if getattr(self, name) <= 0.0:
                raise ProblemError(f"{name} must be positive for section = \"box\", got {getattr(self, name)!r}")
        for name, across, size in (("flange_thickness", "height", self.height), ("web_thickness", "width", self.width)):
            if 2.0 * getattr(self, name) >= size:
                raise ProblemError(f"the box's walls meet: 2 x {name} ({2.0 * getattr(self, name):g} m) is not less "
                                   f"than the {across} ({size:g} m); give thinner walls, or section = \"rectangle\"")

    # Section properties (problem/section.py).
    @property
    def cross_section(self) -> Section:
        """The section as one value: the rectangle h x w, or the box with its walls."""
        return Section(self.height, self.width, self.web_thickness, self.flange_thickness)

    @property
    def area(self) -> float:
        return self.cross_section.area

    @property
    def second_moment(self) -> float:
        """I_z = int y^2 dA, bending in the luffing plane (about local z), m^4 (w h^3 / 12 for the rectangle)."""
        return self.cross_section.second_moment

    @property
    def overhang(self) -> float:
        """Length from the pin A2 to the tip, m."""
        return self.length - self.pin_distance

    def with_(self, **changes) -> "Boom":
        return dataclasses.replace(self, **changes)



def boom_record(boom: Boom) -> dict:
    """The boom's fields as a plain mapping (stored results, cache keys, boom_from_dict reads it back):
    the wall fields only for a box, so that every record of a rectangular boom is what it was before
    boxes existed, key for key."""
    record = dataclasses.asdict(boom)
    if boom.section == "rectangle":
        for name in ("section", "web_thickness", "flange_thickness"):
            del record[name]
    return record


def check_solvable(boom: Boom) -> Boom:
    """The boom, if the ANCF-FFR matrices of it are solvable in float64 (MAGNITUDES and the ratios
    above); else a ProblemError naming the field. Every ANCF model checks it (ancf.assembly.assemble),
    and so does every configuration file (boom_from_dict), before any work. Boom itself allows more:
    closed-form beam theory takes its limits (H -> 0, a -> 0, ...) through it."""
    for name, (low, high, unit) in MAGNITUDES.items():
        value = abs(getattr(boom, name))
        if value != 0.0 and not low <= value <= high:
            raise ProblemError(f"{name} = {getattr(boom, name)!r} {unit} is outside [{low:g}, {high:g}] {unit}, "
                               "the range of any boom in which its matrices fit float64; give it in SI units")
    for name in ("height", "width"):
        slender = boom.length / getattr(boom, name)
        if not MIN_SLENDERNESS <= slender <= MAX_SLENDERNESS:
            raise ProblemError(
                f"{name} = {getattr(boom, name)!r} m makes length / {name} = {slender:.3g}, outside "
                f"[{MIN_SLENDERNESS:g}, {MAX_SLENDERNESS:g}]: a beam, and one whose stiffness matrix float64 "
                f"can still solve; give {name} between {boom.length / MAX_SLENDERNESS:.3g} and "
                f"{boom.length / MIN_SLENDERNESS:.3g} m")
    ratio = boom.hinge_offset / boom.length
    if not HINGE_RATIO[0] <= ratio <= HINGE_RATIO[1]:
        raise ProblemError(
            f"hinge_offset = {boom.hinge_offset!r} m is {ratio:.3g} of the length, outside "
            f"[{HINGE_RATIO[0]:g}, {HINGE_RATIO[1]:g}]: give it between {HINGE_RATIO[0] * boom.length:.3g} "
            f"and {HINGE_RATIO[1] * boom.length:.3g} m")
    shortest = min(boom.pin_distance, boom.length - boom.pin_distance) / boom.length
    if shortest < MIN_PIN_RATIO:
        raise ProblemError(
            f"pin_distance = {boom.pin_distance!r} m leaves {shortest:.3g} of the length between A2 and "
            f"{'A1' if boom.pin_distance < boom.length / 2 else 'the tip'}, below {MIN_PIN_RATIO:g}: the "
            f"elements' lengths would differ too much; give it between {MIN_PIN_RATIO * boom.length:.3g} and "
            f"{(1 - MIN_PIN_RATIO) * boom.length:.3g} m")
    return boom

def frame(phi: float) -> np.ndarray:
    """Rotation of the rigid boom frame at angle phi: columns e_x, e_y, e_z (BENCHMARK.md sec. 2)."""
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# The one allowed range of the boom angle phi: [-90, 90] degrees. The equations hold at any angle (the
# index sets of eq. 40 are regular at every phi); the limit is the machine's. A luffing boom moves
# between hanging straight down and standing upright: past upright it would lean back over its hinge,
# which the luffing cylinder pinned at A2 cannot drive. Within it lie the paper's statics (0-60 deg)
# and its luffing motion (0-0.5 rad). Every command line, campaign file and solver checks angles here.
ANGLE_LIMIT_DEG = 90.0


def check_angle(phi) -> float:
    """A boom angle in radians within +-ANGLE_LIMIT_DEG, checked."""
    if isinstance(phi, bool) or not isinstance(phi, (int, float, np.floating, np.integer)):
        raise ProblemError(f"boom angle must be a number (radians), got {phi!r}")
    phi = float(phi)
    if not math.isfinite(phi):
        raise ProblemError(f"boom angle must be a finite number, got {phi!r}")
    if abs(phi) > math.radians(ANGLE_LIMIT_DEG):
        raise ProblemError(f"boom angle {phi!r} rad is outside [-pi/2, pi/2] (-{ANGLE_LIMIT_DEG:g} to "
                           f"{ANGLE_LIMIT_DEG:g} degrees: from hanging down to upright); give it in radians")
    return phi


def check_angle_deg(angle, what: str = "boom angle") -> float:
    """A boom angle in degrees (campaign files, command lines) within +-ANGLE_LIMIT_DEG, checked."""
    if isinstance(angle, bool) or not isinstance(angle, (int, float, np.floating, np.integer)):
        raise ProblemError(f"{what} must be a number of degrees, got {angle!r}")
    angle = float(angle)
    if not (math.isfinite(angle) and abs(angle) <= ANGLE_LIMIT_DEG):
        raise ProblemError(f"{what} {angle!r} deg is not within [-{ANGLE_LIMIT_DEG:g}, {ANGLE_LIMIT_DEG:g}] "
                           "degrees (from hanging down to upright); give boom angles in degrees in that range")
    return angle


def check_nodes(n_nodes) -> int:
    """A node count: at least 3, because A2 must be a node strictly between A1 and the tip."""
    if isinstance(n_nodes, bool) or not isinstance(n_nodes, (int, np.integer)):
        raise ProblemError(f"number of nodes must be a whole number, got {n_nodes!r}")
    if n_nodes < 3:
        raise ProblemError(
            f"number of nodes must be at least 3 (A1, A2 and the tip are nodes), got {n_nodes}")
    return int(n_nodes)


def boom_from_dict(data: dict, source: str = "configuration") -> Boom:
    """A Boom from a mapping of field names to values; unknown names are errors."""
    if not isinstance(data, dict):
        raise ProblemError(f"{source}: [boom] must be a table of name = value")
    known = {f.name for f in fields(Boom)}
    unknown = sorted(set(data) - known)
    if unknown:
        import difflib
        near = difflib.get_close_matches(unknown[0], sorted(known), n=1, cutoff=0.6)
        raise ProblemError(
            f"{source}: unknown field(s) {', '.join(unknown)} in [boom]"
            + (f" (did you mean {near[0]}?)" if near else "") + f"; known fields are {', '.join(sorted(known))}")
    try:
        return check_solvable(Boom(**data))
    except ProblemError as err:
        raise ProblemError(f"{source}: {err}") from None


def read_toml(path, what: str = "configuration file") -> dict:
    """The tables of a TOML file; a missing or broken file is a ProblemError that says which."""
    import tomllib                       # here, not at the top: a solver run reads no file
    path = Path(path)
    if path.is_dir():
        raise ProblemError(f"{what} {path} is a folder: give the TOML file in it")
    if not path.is_file():
        raise ProblemError(f"{what} {path} does not exist")
    try:
        return tomllib.loads(path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as err:
        raise ProblemError(f"{what} {path} is not UTF-8 text (byte {err.start}: {err.reason}); TOML files are "
                           "UTF-8: save it as such") from None
    except tomllib.TOMLDecodeError as err:
        raise ProblemError(f"{path} is not valid TOML: {err}") from None


def load_boom(path) -> Boom:
    """Read a Boom variant from the [boom] table of a TOML file (missing fields keep the paper's value)."""
    return boom_from_dict(read_toml(path).get("boom", {}), source=str(path))


PAPER = Boom()
PAPER_ANGLES_DEG = (0.0, 15.0, 30.0, 45.0, 60.0)
PAPER_NODE_COUNTS = (4, 10, 16, 22, 28)
PAPER_TIP_MASSES = (0.0, 50.0)
