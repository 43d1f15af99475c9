"""The versions of the libraries a solid process actually imported, for the provenance of its results."""
from __future__ import annotations

import sys


def imported_versions() -> dict:
    """name -> version of the numerical libraries loaded in this process (those not loaded are left out)."""
    out = {}
    for name in ("dolfinx", "ffcx", "basix", "ufl", "petsc4py", "slepc4py", "mpi4py", "gmsh", "numpy", "scipy"):
        module = sys.modules.get(name)
        version = getattr(module, "__version__", None) if module else None
        if version:
            out[name] = str(version)
    return out
