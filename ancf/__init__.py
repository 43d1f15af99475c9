"""ANCF-FFR: the beam solver of Han, Liu, Yang and Zhang (Mechanika 2018) for a luffing boom.

The public API (ancf/api.py), loaded on first use so that `import ancf.constraints` stays light:

    from problem.boom import Boom
    import ancf
    w = ancf.static_deflection(Boom(tip_mass=50.0), angle_deg=30.0, nodes=28)      # m
    run = ancf.luffing(Boom(), nodes=10, profile="paper", t_end=10.0)              # run.t, run.tip_deflection
"""
API = ("static_deflection", "luffing", "natural_frequencies")


def __getattr__(name):
    if name in API:
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module 'ancf' has no attribute {name!r}")
