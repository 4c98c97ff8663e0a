"""What every quadtrack figure shares: resolution, state names and units, human names of the controllers,
and the marks for disturbance times and saturation. The static figures import it; one module, not one
per script."""
import math

import safeio  # noqa: E402  (tools/ is on sys.path wherever figstyle is imported)

DPI = safeio.FIGURE_DPI

# One palette for the PNG figures and the interactive pages: run i of a figure has COLORS[i] in both.
COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2"]

STATES = ["x", "y", "z", "phi", "theta", "psi"]
SYMBOLS = {"x": "x", "y": "y", "z": "z", "phi": "φ", "theta": "θ", "psi": "ψ"}
UNITS = {"x": "m", "y": "m", "z": "m", "phi": "rad", "theta": "rad", "psi": "rad"}
ISE_UNITS = {s: ("m²·s" if UNITS[s] == "m" else "rad²·s") for s in STATES}

CONTROLLERS = {
    "underactuated_hinf": "MPCxy + underactuated NL H∞ (proposed)",
    "fully_actuated_hinf_mpcxyz": "MPCxyz + NL H∞ (baseline)",
    "cascade_pid": "cascaded PID (PX4-style)",
    "geometric_se3": "geometric SE(3) (Lee et al.)",
}


def controller_name(code):
    """A reader's name for a controller type; an unknown one is shown as it is."""
    return CONTROLLERS.get(code, code)


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def disturbance_times(d):
    """Times at which any disturbance column of a trajectory changes (the schedule's steps)."""
    cols = [k for k in ("dist_fx", "dist_fy", "dist_fz", "dist_mx", "dist_my", "dist_mz") if k in d]
    times = []
    for i in range(1, len(d["t"])):
        if any(d[k][i] != d[k][i - 1] for k in cols):
            times.append(d["t"][i])
    return times


DIST_NAMES = {"dist_fx": ("F_x", "N"), "dist_fy": ("F_y", "N"), "dist_fz": ("F_z", "N"),
              "dist_mx": ("M_x", "N·m"), "dist_my": ("M_y", "N·m"), "dist_mz": ("M_z", "N·m")}


def disturbance_events(d):
    """(t, label) at each disturbance step: what changed, to what, e.g. "F_x 1 N" or "M_z 0 N·m"."""
    cols = [k for k in DIST_NAMES if k in d]
    events = []
    for i in range(1, len(d["t"])):
        changed = [k for k in cols if d[k][i] != d[k][i - 1]]
        if changed:
            events.append((d["t"][i], ", ".join(f"{DIST_NAMES[k][0]} {d[k][i]:g} {DIST_NAMES[k][1]}" for k in changed)))
    return events


def legend_above(fig, axes_list, title="", ncol=2, fontsize=7):
    """The figure's title and legend in a band of their own above the panels, so that the legend never
    covers data: the handles of every axis (each label once). The figure is made taller by the band and
    its panels are laid out below it (tight_layout). Call after drawing, before saving."""
    seen, handles, labels = set(), [], []
    for ax in axes_list:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab and lab not in seen and not lab.startswith("_"):
                seen.add(lab)
                handles.append(h)
                labels.append(lab)
    title_in = 0.32 if title else 0.0
    rows = math.ceil(len(labels) / ncol)
    legend_in = (0.08 + rows * fontsize / 72 * 1.3) if handles else 0.0  # rows of text with their spacing
    w, h = fig.get_size_inches()
    H = h + title_in + legend_in
    fig.set_size_inches(w, H)
    if title:
        fig.suptitle(title, fontsize=10, y=1 - 0.06 / H, va="top")
    if handles:
        fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 1 - (title_in + 0.02) / H), ncol=ncol,
                   fontsize=fontsize, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 1 - (title_in + legend_in) / H))


def saturation_intervals(d):
    """[t0, t1] spans where the run's `saturated` column is 1."""
    if "saturated" not in d:
        return []
    spans, start = [], None
    t, s = d["t"], d["saturated"]
    for i in range(len(t)):
        if s[i] and start is None:
            start = t[i]
        if not s[i] and start is not None:
            spans.append((start, t[i]))
            start = None
    if start is not None:
        spans.append((start, t[-1]))
    return spans


def mark_time_axis(ax, times, spans, first=True):
    """Disturbance steps as thin vertical lines, saturation as a shaded band (labelled once). `times` are
    times or (t, label) pairs (disturbance_events); on the first panel each line is labelled with what
    stepped, along its top."""
    for k, ev in enumerate(times):
        t, what = ev if isinstance(ev, tuple) else (ev, "")
        ax.axvline(t, color="0.45", lw=0.7, ls=(0, (2, 2)), label="disturbance step" if first and k == 0 else None)
        if first and what:
            ax.annotate(what, xy=(t, 1), xycoords=("data", "axes fraction"), xytext=(0, 2), textcoords="offset points",
                        ha="center", va="bottom", fontsize=6, color="0.3", annotation_clip=False)
    for k, (a, b) in enumerate(spans):
        ax.axvspan(a, b, color="tab:red", alpha=0.12, lw=0, label="input saturated" if first and k == 0 else None)
