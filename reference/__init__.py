"""The references: the 3D solid in dolfinx, its error rule, closed-form beam theory.

The supports the solid realizes, by name (each one's realization is reference/supports.py's, and
reference/solid.py's Model): a campaign file's [reference] support and check_support are checked
against these without importing dolfinx.
"""
SUPPORTS = ("rigid-arm", "stiff-arm", "clamped")
HALF_SUPPORTS = ("rigid-arm", "clamped")  # symmetric about z = 0: solved on the half model (Model, half=True)
