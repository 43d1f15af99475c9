"""gmsh, imported without its change to Ctrl-C (meshes/boom_mesh.py meshes with it; verify/cache.py reads its
version): a module of its own, so that what imports it for the version alone does not depend on the mesh
generator's code (verify/cache.py code_digest)."""
from __future__ import annotations

import signal
import sys
import threading


def import_gmsh():
    """The gmsh module, imported without its change to Ctrl-C: gmsh 4.8 (Debian 12) sets SIGINT to SIG_DFL
    when imported, so that a Ctrl-C after it (on a campaign whose meshes were all cached, for the whole run)
    killed the process at once, silently, its children left to notice alone, instead of raising
    KeyboardInterrupt (the campaign's clean stop). Every import of gmsh in the project goes through here,
    dolfinx's gmshio after it (reference/fenicsx.py)."""
    if "gmsh" in sys.modules or threading.current_thread() is not threading.main_thread():
        import gmsh
        return gmsh
    before = signal.getsignal(signal.SIGINT)
    try:
        import gmsh
    finally:
        if before is not None and signal.getsignal(signal.SIGINT) is not before:
            signal.signal(signal.SIGINT, before)
    return gmsh
