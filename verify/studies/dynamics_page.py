"""The dynamics study's page: w(t) against the reference by stage, the luffing animation, the tables of
the dynamic gate, the frequencies and the reference's own error (verify/studies/dynamics.py section)."""
from __future__ import annotations

import io
import math

import numpy as np

from problem import luffing
from problem.boom import boom_from_dict, frame

from ..ancf_cases import shape_of
from ..dynamic_metrics import INGREDIENTS, STAGES
from ..page import DPI, FULL_WIDTH, MIN_FONT_PT, fmt, png, pyplot, smallest_font_px

DYNAMIC_TEXT = (
    "The boom starts from its static equilibrium at phi = 0 and luffs at 0.1 rad/s for 5 s (eq. 65 read as "
    "the angular velocity), then holds. The velocity steps at t = 0 and 5 s are impulses: ANCF-FFR solves the "
    "impulsive momentum balance M dv = C_e^T Lambda with C_e (v + dv) = -C_t for the velocity just after each "
    "step, then restarts Newmark (beta = 1/4, gamma = 1/2) from consistent accelerations; the 3D solid, in the "
    "rotating boom frame, takes the impulse of the Euler load -rho dOmega x (X - O) exactly: its reference is a "
    "modal superposition (reference/modal.py, reference/modal_response.py) of the supported solid's first modes "
    "with a static correction for the rest, each mode integrated in closed form between the profile's breaks "
    "(no time step), Coriolis and centrifugal couplings kept as dense modal matrices. The smoothed "
    "profile ramps the velocity over 0.5 s and has no impulse. w(t) is measured against the rigid boom at phi(t).")


def _dyn_runs(dyn, profile, mass):
    """The judged element's ANCF runs (by N) and the solid run of (profile, mass)."""
    judged = dyn["campaign"].get("elements", ["paper"])[0]
    ancf = sorted((r for r in dyn["runs"]["ancf"] if r["profile"] == profile and r["tip_mass"] == mass
                   and r.get("element", "paper") == judged), key=lambda r: r["n_nodes"])
    solid = [r for r in dyn["runs"]["solid"] if r["profile"] == profile and r["tip_mass"] == mass]
    return ancf, solid


# The paper's figures (Han et al. 2018) that the dynamic figures reproduce: one place.
PAPER_DYNAMIC_FIGURES = {("paper", 0.0): {"overview": 6, "stages": (7, 8, 9, 10)},
                         ("paper", 50.0): {"overview": 11, "stages": (12, 13, 14, 15)}}


def paper_figures(profile, mass):
    """The paper's dynamic figures of (profile, tip mass): overview and the four stages, or None."""
    return PAPER_DYNAMIC_FIGURES.get((profile, float(mass)))


def figure_dynamic_history(dyn, profile, mass, window=None):
    """w(t) of every N and the reference: the paper's Figs. 6 and 11 (window=None) or a stage zoom."""
    ancf, solid = _dyn_runs(dyn, profile, mass)
    if not ancf:
        return None
    figs = paper_figures(profile, mass)
    windows = [(f"0-{dyn['campaign']['t_end']:g} s", 0.0, dyn["campaign"]["t_end"])] if window is None else [
        (f"{name} {a:g}-{b:g} s" + (f" (paper's Fig. {figs['stages'][k]})" if figs else ""), a, b)
        for k, (name, a, b) in enumerate(STAGES)]
    fig, axes = pyplot().subplots(1 if window is None else 2, 1 if window is None else 2,
                             figsize=(FULL_WIDTH, 4.6) if window is None else (FULL_WIDTH, 8.4), squeeze=False)
    for ax, (title, a, b) in zip(axes.ravel(), windows):
        for r in ancf:
            t = np.asarray(r["t"])
            m = (t >= a) & (t <= b)
            ax.plot(t[m], 1e3 * np.asarray(r["w"])[m], lw=0.9, label=f"ANCF N = {r['n_nodes']}")
        for r in solid:
            t = np.asarray(r["t"])
            m = (t >= a) & (t <= b)
            ax.plot(t[m], 1e3 * np.asarray(r["w"])[m], "k-", lw=1.8, alpha=0.7,
                    label=f"3D solid, {r['level']}, {r['modes']} modes")
        ax.set(title=title, xlabel="t (s)", ylabel="w (mm)")
        ax.grid(alpha=0.3)
    axes.ravel()[0].legend(fontsize=MIN_FONT_PT + 0.5)
    fig.suptitle(f"Tip deflection during luffing, {profile} profile, m = {mass:g} kg"
                 + (f" (paper's Fig. {figs['overview']})" if figs and window is None else ""))
    fig.tight_layout()
    return png(fig)


ANIMATION_FRAME_S = 0.125      # s between frames (shown at real speed)
ANIMATION_DPI = 90


def animation_run(dyn, n_nodes):
    """(ANCF run, solid run or None) of the animation: the first profile and tip mass at n_nodes (or the
    largest N that kept its shape)."""
    shaped = [r for r in dyn["runs"]["ancf"] if "shape" in r]
    if not shaped:
        return None, None
    first = (dyn["campaign"]["profiles"][0], dyn["campaign"]["tip_masses"][0])
    pick = [r for r in shaped if (r["profile"], r["tip_mass"]) == first] or shaped
    run = next((r for r in pick if r["n_nodes"] == n_nodes), max(pick, key=lambda r: r["n_nodes"]))
    solid = _dyn_runs(dyn, run["profile"], run["tip_mass"])[1]
    return run, solid[0] if solid else None


def magnification_for(boom, w_max):
    """A round factor (1, 2 or 5 x 10^k) that makes the largest deflection up to 15 % of the boom."""
    target = 0.15 * boom["length"] / max(abs(w_max), 1e-12)
    k = math.floor(math.log10(target))
    return max(m * 10 ** k for m in (1, 2, 5) if m * 10 ** k <= target)


def _gif(fig, draw, frames, duration_ms: float, colors: int = 96) -> bytes:
    """An animated GIF of draw(k) for k in frames: one palette for all frames and no dithering, so that
    unchanged parts of a frame stay identical and Pillow stores only what changed."""
    from PIL import Image
    images, palette = [], None
    for k in frames:
        draw(k)
        fig.canvas.draw()
        rgb = Image.frombuffer("RGBA", fig.canvas.get_width_height(), bytes(fig.canvas.buffer_rgba())).convert("RGB")
        if palette is None:
            palette = rgb.quantize(colors=colors, dither=Image.Dither.NONE)
        images.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=round(duration_ms), loop=0)
    return buf.getvalue()


def figure_animation(dyn, boom, n_nodes):
    """GIF of the luffing motion: the ANCF centre line and the solid's tip, deflections magnified, with
    w(t) beside it; (gif bytes, caption, smallest font in px) or None when no run kept its shape."""
    run, solid = animation_run(dyn, n_nodes)
    if run is None:
        return None
    t_shape, r, d = shape_of(run, boom_from_dict(boom))        # positions and deflections, every frame
    step = max(1, round(ANIMATION_FRAME_S / max(np.diff(t_shape).mean(), 1e-12))) if len(t_shape) > 1 else 1
    frames = list(range(0, len(t_shape), step))
    profile = luffing.PROFILES[run["profile"]]
    L = boom["length"]

    w_all = np.asarray(run["w"])
    mag = magnification_for(boom, np.max(np.abs(w_all)))
    fig, (ax, bx) = pyplot().subplots(1, 2, figsize=(10.6, 4.0), dpi=ANIMATION_DPI,
                                      gridspec_kw={"width_ratios": [1.35, 1]})
    ax.set(xlabel="r1 (m)", ylabel="r2 (m)", aspect="equal",
           title=f"deflection from the rigid boom magnified {mag:g}x")
    def shown_at(k):
        """The nodes as drawn at frame k (deflection magnified), the rigid boom's and e_y(phi)."""
        base = (r[k] - d[k])[:, :2]
        return base + mag * d[k][:, :2], base, frame(profile(t_shape[k])[0])[:2, 1]

    reach = np.vstack([np.vstack(shown_at(k)[:2]) for k in frames] + [np.zeros((1, 2))])
    pad = 0.05 * L
    ax.set_xlim(reach[:, 0].min() - pad, reach[:, 0].max() + pad)
    ax.set_ylim(reach[:, 1].min() - pad, reach[:, 1].max() + 3 * pad)
    ax.grid(alpha=0.3)
    ax.plot([0], [0], "ko", ms=5)
    rigid_line, = ax.plot([], [], color="0.6", lw=3, alpha=0.6, label="rigid boom at phi(t)")
    ancf_line, = ax.plot([], [], "C0-", lw=2, label=f"ANCF-FFR N = {run['n_nodes']}")
    solid_dot, = ax.plot([], [], "ko", ms=7, mfc="none", mew=2, label="3D solid tip" if solid else "")
    stamp = ax.text(0.02, 0.95, "", transform=ax.transAxes, va="top")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, 0.9), fontsize=9.5)     # the boom never reaches there
    t_w = np.asarray(run["t"])
    bx.plot(t_w, 1e3 * w_all, "C0-", lw=1.2, label=f"ANCF-FFR N = {run['n_nodes']}")
    if solid:
        bx.plot(solid["t"], 1e3 * np.asarray(solid["w"]), "k-", lw=1.6, alpha=0.6, label=f"3D solid, {solid['level']}")
    cursor = bx.axvline(0.0, color="r", lw=1)
    bx.set(xlabel="t (s)", ylabel="tip deflection w (mm)", title="w(t)")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=9.5, loc="lower right")
    fig.tight_layout()

    def draw(k):
        t = t_shape[k]
        phi = profile(t)[0]
        shown, base, ey = shown_at(k)
        rigid_line.set_data(base[:, 0], base[:, 1])
        ancf_line.set_data(shown[:, 0], shown[:, 1])
        if solid:
            w_solid = float(np.interp(t, solid["t"], solid["w"]))
            tip = base[-1] + mag * w_solid * ey
            solid_dot.set_data([tip[0]], [tip[1]])
        stamp.set_text(f"t = {t:4.1f} s, phi = {math.degrees(phi):4.1f} deg")
        cursor.set_xdata([t, t])
        return rigid_line, ancf_line, solid_dot, stamp, cursor

    gif = _gif(fig, draw, frames,
               duration_ms=1000 * step * float(np.diff(t_shape).mean()) if len(t_shape) > 1 else 1000)
    font_px = smallest_font_px(fig) * ANIMATION_DPI / DPI
    pyplot().close(fig)
    caption = (f"The luffing motion, {run['profile']} profile, m = {run['tip_mass']:g} kg, {t_shape[0]:g}-"
               f"{t_shape[-1]:g} s at real speed: the ANCF-FFR centre line (N = {run['n_nodes']}, through its nodes)"
               + (f" and the 3D solid's tip ({solid['level']} level, modal)" if solid else "")
               + f", their deflections from the rigid boom (grey) magnified {mag:g}x; right: w(t) with the "
               "current time in red. "
               + (f"The motion behind the paper's Figs. {figs['overview']}-{figs['stages'][-1]} (the paper has no "
                  "animation)." if (figs := paper_figures(run["profile"], run["tip_mass"])) else
                  "The paper has no figure of this profile and tip mass."))
    return gif, caption, round(font_px, 2)


REFERENCE_ERROR_TEXT = (
    "Each ingredient of the modal reference's own error is a percentage of the reference's swing (max w - min w "
    "over the run). Modes: the bound on what the modes left out add to w at any instant (docs/modal_truncation.md), "
    "the same in every stage. Mesh: the largest difference over the stage between the judged level and the check "
    "level, K modes on both (the finer of the two is the more accurate, so this bounds the coarser one's error). "
    "Time: the closed-form integration against DOP853. Total: their sum, judged against the target.")


def reference_error_table(rows, target):
    """Per (profile, mass, stage): each ingredient and the total, % of the swing, against the target."""
    names = [n for n in INGREDIENTS if any(n in r for r in rows)]
    lines = ["| profile | m (kg) | stage | swing (mm) | " + " | ".join(f"{n} (% of swing)" for n in names)
             + f" | total (%) | below {100 * target:g} % |", "|---|---|---|---|" + "---|" * (len(names) + 2)]
    for r in rows:
        lines.append(f"| {r['profile']} | {r['tip_mass']:g} | {r['stage']} | {1e3 * r['swing']:.2f} | "
                     + " | ".join(fmt(100 * r[n] if n in r else None, '.4f') for n in names)
                     + f" | {100 * r['total']:.4f} | {'yes' if r['total'] < target else 'FAIL'} |")
    if rows:
        what = rows[0]["what"]
        lines += ["", "Resolutions compared: " + "; ".join(f"{n}: {what[n]}" for n in names if n in what) + "."]
    return lines


def dynamic_acceptance_table(checks):
    """The dynamic gate's criteria as verify/verdict.py judged them: measured + own error against the tolerance."""
    lines = ["| run | criterion | measured error (%) | reference's own error (%) | error + own error (%) "
             "| tolerance (%) | result |", "|---|---|---|---|---|---|---|"]
    for k in checks:
        lines.append(f"| {k['where']} | {k['what']} | {fmt(100 * k['measured'], '.3f')} | "
                     f"{fmt(None if k['reference_error'] is None else 100 * k['reference_error'], '.4f')} | "
                     f"{fmt(100 * k['bound'], '.3f')} | {100 * k['tolerance']:g} | "
                     f"{'pass' if k['passed'] else 'FAIL'} |")
    return lines


def dynamic_table(rows, compared_nodes, model_column="N"):
    lines = [f"| profile | m (kg) | {model_column} | stage | max error / swing (%) | max error / stage amplitude (%) "
             "| amplitude error (%) | frequency model (Hz) | frequency ref. (Hz) | frequency error (%) "
             "| phase lag (ms) | phase lag (deg) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["n_nodes"] not in compared_nodes:
            continue
        fe = r["frequency_error"]
        lines.append(f"| {r['profile']} | {r['tip_mass']:g} | {r['n_nodes']} | {r['stage']} | "
                     f"{fmt(100 * r['max_error_swing'] if 'max_error_swing' in r else None, '.2f')} | "
                     f"{100 * r['max_error']:.2f} | {100 * r['amplitude_error']:.2f} | {fmt(r['frequency'], '.3f')} | "
                     f"{fmt(r['frequency_ref'], '.3f')} | {fmt(100 * fe if fe is not None else None, '.2f')} | "
                     f"{1e3 * r['phase_lag_s']:.1f} | {fmt(r['phase_lag_deg'], '.1f')} |")
    return lines


def frequency_table(dyn):
    """One row per model and mass: its first in-plane frequency and all it computed, labelled."""
    models = [(f"ANCF N = {r['n_nodes']}" + ("" if r.get("element", "paper") == "paper" else f" {r['element']}"), r,
               [(f, "in" if share > 0.5 else "out") for f, share in zip(r["frequencies"], r["in_plane_fraction"])])
              for r in dyn["runs"]["ancf"]]
    models += [("-".join(word.capitalize() for word in r["theory"].split("-")) + " beam (reference/beam_theory.py)", r,
                [(f, "in") for f in r["frequencies"]]) for r in dyn["runs"].get("beam", [])]
    models += [(f"3D solid {r['level']}", r, [(f, kind.split("-")[0]) for f, kind in r["frequencies"]])
               for r in dyn["runs"]["solid"]]
    lines = ["| model | m (kg) | first in-plane natural frequency (Hz) | all computed (Hz) |", "|---|---|---|---|"]
    seen = set()
    for label, r, freqs in models:
        if (label, r["tip_mass"]) in seen:
            continue
        seen.add((label, r["tip_mass"]))
        lines.append(f"| {label} | {r['tip_mass']:g} | {fmt(r['first_in_plane_frequency'], '.4f')} | "
                     + ", ".join(f"{f:.3f} ({kind})" for f, kind in freqs) + " |")
    return lines
