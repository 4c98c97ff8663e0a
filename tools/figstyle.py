"""What every quadtrack figure shares: resolution, state names and units, human names of the controllers,
and the marks for disturbance times and saturation. The static figures import it; one module, not one
per script."""
import math

DPI = 150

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
    """Disturbance steps as thin vertical lines, saturation as a shaded band (labelled once)."""
    for k, t in enumerate(times):
        ax.axvline(t, color="0.45", lw=0.7, ls=(0, (2, 2)), label="disturbance step" if first and k == 0 else None)
    for k, (a, b) in enumerate(spans):
        ax.axvspan(a, b, color="tab:red", alpha=0.12, lw=0, label="input saturated" if first and k == 0 else None)
