"""The references: the 3D solid in dolfinx, its error rule, closed-form beam theory.

The solid runs as `python -m reference JOB.json` (reference/__main__.py; the job schema and its runs:
reference/jobs.py), on its own and in the campaign's subprocesses (verify/solid_process.py).

The supports the solid realizes, by name (each one's realization is reference/supports.py's; the
half model is reference/solid.py's Model): a campaign file's [reference] support and check_support,
and a job's support, are checked against these without importing dolfinx.

The public API (reference/api.py: solve, static_deflection, luffing, beam_deflection), loaded on first use so
that this package's constants stay importable without dolfinx, scipy or a mesh.
"""
SUPPORTS = ("rigid-arm", "stiff-arm", "clamped")
HALF_SUPPORTS = ("rigid-arm", "stiff-arm", "clamped")   # symmetric about z = 0: the half model (Model, half=True)
# The one default of every supported solve (reference/supports.py: K, M, K + c M, the nonlinear solid's tangent: all
# symmetric): MUMPS Cholesky with QAMD, fewer flops than LU with PORD. Two factorizations of the boom's
# ill-conditioned K differ in w by its round-off (docs/design.md). Here, so that the report names it
# without importing dolfinx.
FACTORIZATION, ORDERING = "cholesky", "qamd"

API = ("solve", "static_deflection", "luffing", "beam_deflection")


def __getattr__(name):
    if name in API:
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module 'reference' has no attribute {name!r}")
