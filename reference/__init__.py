"""The references: the 3D solid in dolfinx, its error rule, closed-form beam theory.

The solid runs as `python -m reference JOB.json` (reference/__main__.py; the job schema and its runs:
reference/jobs.py), on its own and in the campaign's subprocesses (verify/solid_process.py).

The supports the solid realizes, by name (each one's realization is reference/supports.py's; the
half model is reference/solid.py's Model): a campaign file's [reference] support and check_support,
and a job's support, are checked against these without importing dolfinx.
"""
SUPPORTS = ("rigid-arm", "stiff-arm", "clamped")
HALF_SUPPORTS = ("rigid-arm", "clamped")  # symmetric about z = 0: solved on the half model (Model, half=True)
