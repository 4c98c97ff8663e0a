#!/usr/bin/env python3
"""Self-contained interactive pages of quadtrack results (what `quadtrack view` runs).

Usage: view.py --out FILE DIR [DIR ...]

DIR is a result directory of `quadtrack run` (metrics.json, trajectory.csv), `compare` (compare.json) or
`sweep` (summary.json, runs.csv). With one DIR the page is written to FILE. With several, each DIR gets
its own DIR/view.html and FILE is an index page linking them.

A page embeds plotly.js and its data, so it opens from a file with no network: no <script src>, no
external <link>. Run pages: a rotatable 3-D path with its reference; time series of position, attitude,
inputs and errors whose time axes are linked (zooming one zooms all), with the disturbance steps marked
and saturation shaded; the metrics beside them. Compare pages overlay every controller. Sweep pages show
the ISE distributions, the failure count with its 95 % interval, and the worst run.

Exit 0 when written; 2 for a directory that is not a quadtrack result; 3 without python3-plotly."""
import argparse
import csv
import html
import json
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figstyle  # noqa: E402

try:
    import plotly.graph_objects as go
    from plotly.offline import get_plotlyjs
    from plotly.subplots import make_subplots
except ImportError as exc:
    print(f"view.py: needs plotly (Debian: apt-get install python3-plotly): {exc}", file=sys.stderr)
    sys.exit(3)

COLORS = figstyle.COLORS


class NotAResult(Exception):
    pass


def load_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}

    def num(v):
        try:
            return float(f"{float(v):.7g}")  # 7 digits draw any figure; the CSV keeps the full record
        except ValueError:
            return v
    return {k: [num(r[k]) for r in rows] for k in rows[0]}


def yaml_value(path, section, key):
    """A `key:` directly under a top-level `section:` of a resolved scenario (no YAML library needed)."""
    cur = ""
    try:
        with open(path, encoding="utf-8") as f:
            for line in f:
                top = re.match(r"^(\w+):", line)
                if top:
                    cur = top.group(1)
                    continue
                m = re.match(r"^  (\w+):\s*(.*)$", line)
                if m and cur == section and m.group(1) == key:
                    return m.group(2).strip()
    except OSError:
        pass
    return ""


def scenario_name(path, d):
    """The top-level `name:` of a resolved scenario, else the directory's name."""
    try:
        with open(path, encoding="utf-8") as f:
            for line in f:
                if line.startswith("name:"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return os.path.basename(os.path.normpath(d))


def num_text(s):
    """A number of the resolved YAML as a reader writes it (1.3999999999999999 → 1.4); lists element-wise."""
    def one(x):
        try:
            return f"{float(x):.6g}"
        except ValueError:
            return x.strip()
    s = s.strip()
    if s.startswith("["):
        return "[" + ", ".join(one(x) for x in s.strip("[]").split(",")) + "]"
    return one(s)


def esc(s):
    return html.escape(str(s))


def fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    return esc(v)


def fig_html(fig, div_id):
    return fig.to_html(full_html=False, include_plotlyjs=False, config={"displaylogo": False})  # plotly 5.4: no div_id


def merged(spans, gap=0.05):
    """Saturation spans closer than `gap` [s] joined, so that a chattering limit is one band, not thousands."""
    out = []
    for a, b in spans:
        if out and a - out[-1][1] < gap:
            out[-1] = (out[-1][0], b)
        else:
            out.append((a, b))
    return out


def mark(fig, times, spans):
    """Disturbance steps as dashed lines and saturation as shaded bands across every row: one shape each
    (x in data units of the shared time axis, y over the whole figure), set at once."""
    shapes = [dict(type="line", xref="x", yref="paper", x0=t, x1=t, y0=0, y1=1,
                   line=dict(width=1, dash="dot", color="#777")) for t in times]
    for i, run_spans in enumerate(spans):
        shapes += [dict(type="rect", xref="x", yref="paper", x0=a, x1=b, y0=0, y1=1, line=dict(width=0),
                        fillcolor=COLORS[i % len(COLORS)], opacity=0.12, layer="below") for a, b in merged(run_spans)]
    fig.update_layout(shapes=shapes)


def time_series(runs, with_refs=True, errors=True, inputs=True, values=True, div_id="ts"):
    """Linked time series of one or more runs: [(label, data)]."""
    groups = [("x", "x_ref", "x [m]"), ("y", "y_ref", "y [m]"), ("z", "z_ref", "z [m]"),
              ("phi", "phi_ref", "φ [rad]"), ("theta", "theta_ref", "θ [rad]"), ("psi", "psi_ref", "ψ [rad]")]
    rows = [(k, r, lab, False) for k, r, lab in groups] if values else []
    if inputs:
        rows += [(k, None, lab, False) for k, lab in
                 [("U1", "U1 [N]"), ("tau_phi", "τ_φ [N·m]"), ("tau_theta", "τ_θ [N·m]"), ("tau_psi", "τ_ψ [N·m]")]]
    if errors:
        rows += [(k, r, lab.split(" ")[0] + " error " + lab.split(" ")[1], True) for k, r, lab in groups]
    fig = make_subplots(rows=len(rows), cols=1, shared_xaxes=True, vertical_spacing=0.012,
                        subplot_titles=[r[2] for r in rows])
    for i, (label, d) in enumerate(runs):
        color = COLORS[i % len(COLORS)]
        for row, (k, rk, _, err) in enumerate(rows, start=1):
            if k not in d:
                continue
            y = d[k]
            if err:
                y = [v - r for v, r in zip(d[k], d[rk])]
                if k in ("phi", "theta", "psi"):
                    y = [figstyle.wrap(v) for v in y]
            fig.add_trace(go.Scatter(x=d["t"], y=y, mode="lines", name=label, legendgroup=label, showlegend=row == 1,
                                     line=dict(color=color, width=1.3)), row=row, col=1)
            if with_refs and rk and not err and (i == 0 or k in ("phi", "theta")):
                fig.add_trace(go.Scatter(x=d["t"], y=d[rk], mode="lines",
                                         name=(label + ": reference") if k in ("phi", "theta") and len(runs) > 1 else "reference",
                                         legendgroup="ref" + (label if k in ("phi", "theta") else ""),
                                         showlegend=row in (1, 4), line=dict(color="black" if k not in ("phi", "theta") else color,
                                                                             width=1, dash="dot")), row=row, col=1)
    ref = runs[0][1]
    mark(fig, figstyle.disturbance_times(ref), [figstyle.saturation_intervals(d) for _, d in runs])
    fig.update_layout(height=170 * len(rows), margin=dict(l=60, r=20, t=40, b=40), hovermode="x unified",
                      legend=dict(orientation="h", y=1.0 + 30.0 / (170 * len(rows)), x=0))
    fig.update_xaxes(title_text="t [s]", row=len(rows), col=1)
    fig.update_annotations(font_size=11)
    return fig_html(fig, div_id)


def path3d(runs, div_id="path3d"):
    fig = go.Figure()
    ref = runs[0][1]
    fig.add_trace(go.Scatter3d(x=ref["x_ref"], y=ref["y_ref"], z=ref["z_ref"], mode="lines", name="reference",
                               line=dict(color="black", width=3, dash="dot")))
    for i, (label, d) in enumerate(runs):
        fig.add_trace(go.Scatter3d(x=d["x"], y=d["y"], z=d["z"], mode="lines", name=label,
                                   line=dict(color=COLORS[i % len(COLORS)], width=4)))
    fig.update_layout(height=520, margin=dict(l=0, r=0, t=30, b=0), legend=dict(x=0, y=1),
                      scene=dict(xaxis_title="x [m]", yaxis_title="y [m]", zaxis_title="z [m]", aspectmode="data"))
    return fig_html(fig, div_id)


def metrics_table(m):
    rows = []
    for key, title, unit in [("ise", "ISE", "ise"), ("iae", "IAE", "iae"), ("rmse", "RMSE", "u"), ("max_abs_error", "max |e|", "u")]:
        if key not in m:
            continue
        for s in figstyle.STATES:
            u = figstyle.ISE_UNITS[s] if unit == "ise" else (figstyle.UNITS[s] + "·s" if unit == "iae" else figstyle.UNITS[s])
            rows.append(f"<tr><td>{title}</td><td>{esc(figstyle.SYMBOLS[s])}</td><td class=n>{fmt(m[key][s])}</td><td>{esc(u)}</td></tr>")
    other = [f"<tr><td colspan=2>{esc(k)}</td><td class=n colspan=2>{fmt(v)}</td></tr>" for k, v in m.items()
             if not isinstance(v, (dict, list))]
    return "<table><tr><th>metric</th><th>state</th><th>value</th><th>unit</th></tr>" + "".join(rows) + "".join(other) + "</table>"


def page(title, body):
    return ("<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8><title>" + esc(title) + "</title>\n"
            "<meta name=generator content=\"quadtrack view\">\n<style>body{font-family:sans-serif;margin:16px;color:#222} .row{display:flex;gap:24px;align-items:flex-start}"
            " .main{flex:1;min-width:0} .side{width:360px;position:sticky;top:8px} table{border-collapse:collapse;font-size:13px}"
            " td,th{border:1px solid #ccc;padding:2px 6px} td.n{text-align:right;font-family:monospace} h1{font-size:20px}"
            " h2{font-size:17px;margin-top:28px}</style>\n"
            "<script type=\"text/javascript\">" + get_plotlyjs() + "</script>\n</head><body>\n"
            + body + "\n</body></html>\n")


def run_page(d):
    mfile = os.path.join(d, "metrics.json")
    with open(mfile, encoding="utf-8") as f:
        m = json.load(f)
    scen = os.path.join(d, "scenario.yaml")
    name = scenario_name(scen, d)
    ctl = figstyle.controller_name(yaml_value(scen, "controller", "type"))
    head = (f"<h1>{esc(name)}: {esc(ctl)}</h1><p>status <b>{esc(m.get('status', '?'))}</b>"
            + (f" ({esc(m.get('status_reason'))} at t = {fmt(m.get('status_time_s'))} s)" if m.get("status_reason") else "")
            + f"; plant mass × {esc(num_text(yaml_value(scen, 'plant', 'mass_scale')))}, inertia × "
              f"{esc(num_text(yaml_value(scen, 'plant', 'inertia_scale')))}"
            + f"; directory <code>{esc(d)}</code></p>")
    traj = os.path.join(d, "trajectory.csv")
    if os.path.exists(traj):
        data = load_csv(traj)
        runs = [(ctl, data)]
        plots = ("<h2>Path</h2>" + path3d(runs) + "<h2>Time series</h2><p>Dotted vertical lines: disturbance steps; "
                 "shaded: input saturated. Zooming one time axis zooms all.</p>" + time_series(runs))
    else:
        plots = "<p>This run was made with <code>--no-log</code>: no trajectory to draw.</p>"
    body = head + "<div class=row><div class=main>" + plots + "</div><div class=side><h2>Metrics</h2>" + metrics_table(m) + "</div></div>"
    return name, page(f"quadtrack: {name}", body)


def compare_page(d):
    with open(os.path.join(d, "compare.json"), encoding="utf-8") as f:
        c = json.load(f)
    parts = [f"<h1>Comparison: {esc(', '.join(figstyle.controller_name(x) for x in c['controllers']))}</h1>"
             f"<p>directory <code>{esc(d)}</code></p>"]
    for k, sc in enumerate(c["scenarios"]):
        runs = []
        for r in sc["runs"]:
            p = os.path.join(d, "runs", f"{sc['name']}__{r['controller']}", "trajectory.csv")
            if os.path.exists(p):
                runs.append((figstyle.controller_name(r["controller"]), load_csv(p)))
        table = ["<table><tr><th>controller</th><th>status</th>" + "".join(
            f"<th>ISE {esc(figstyle.SYMBOLS[s])} [{esc(figstyle.ISE_UNITS[s])}]</th>" for s in figstyle.STATES) + "</tr>"]
        for r in sc["runs"]:
            table.append(f"<tr><td>{esc(figstyle.controller_name(r['controller']))}</td><td>{esc(r['status'])}</td>" + "".join(
                f"<td class=n>{'<b>' if r['ise_best'][i] else ''}{fmt(r['ise'][i])}{'</b>' if r['ise_best'][i] else ''}</td>"
                for i in range(6)) + "</tr>")
        table.append("</table>")
        parts.append(f"<h2>{esc(sc['name'])}</h2>" + "".join(table) + "<p>Bold: the lowest ISE among the runs that ended ok.</p>")
        if runs:
            parts.append(path3d(runs, div_id=f"p3d{k}") + time_series(runs, inputs=False, values=False, div_id=f"ts{k}"))
    return "comparison", page("quadtrack: comparison", "".join(parts))


def sweep_page(d):
    with open(os.path.join(d, "summary.json"), encoding="utf-8") as f:
        s = json.load(f)
    runs = load_csv(os.path.join(d, "runs.csv"))
    scen = os.path.join(d, "sweep.yaml")
    name = scenario_name(scen, d)
    ctl = figstyle.controller_name(yaml_value(scen, "controller", "type"))
    n = len(runs.get("index", []))
    ok = [i for i in range(n) if runs["status"][i] == "ok"]
    ci = s.get("failure_rate_ci95", [0, 0])
    parts = [f"<h1>Campaign {esc(name)}: {esc(ctl)}</h1>",
             f"<p>{n} runs; <b>{s.get('failures', 0)} failed</b> (Clopper–Pearson 95 % interval of the failure rate "
             f"{100 * ci[0]:.2f}–{100 * ci[1]:.2f} %); {s.get('invalid_configs', 0)} invalid samples. "
             f"Directory <code>{esc(d)}</code>.</p>"]
    fig = make_subplots(rows=2, cols=3, subplot_titles=[f"ISE {figstyle.SYMBOLS[x]} [{figstyle.ISE_UNITS[x]}]" for x in figstyle.STATES])
    for k, st in enumerate(figstyle.STATES):
        v = [runs[f"ise_{st}"][i] for i in ok]
        if n <= 64:
            fig.add_trace(go.Scatter(x=[runs["index"][i] for i in ok], y=v, mode="markers", showlegend=False,
                                     marker=dict(color=COLORS[0])), row=k // 3 + 1, col=k % 3 + 1)
        else:
            fig.add_trace(go.Histogram(x=v, showlegend=False, marker=dict(color=COLORS[0])), row=k // 3 + 1, col=k % 3 + 1)
    fig.update_layout(height=620, margin=dict(l=50, r=20, t=40, b=40))
    parts.append(fig_html(fig, "dist"))
    params = [k for k in runs if k not in ("index", "status", "status_reason") and not re.match(r"^(ise|iae|rmse)_", k)]
    rows = ["<table><tr><th>state</th><th>worst ISE</th><th>run</th>" + "".join(f"<th>{esc(p)}</th>" for p in params) + "</tr>"]
    for st in figstyle.STATES:
        if not ok:
            break
        w = max(ok, key=lambda i: runs[f"ise_{st}"][i])
        rows.append(f"<tr><td>{esc(figstyle.SYMBOLS[st])}</td><td class=n>{fmt(runs[f'ise_{st}'][w])}</td>"
                    f"<td class=n>{int(runs['index'][w])}</td>" + "".join(f"<td class=n>{fmt(runs[p][w])}</td>" for p in params) + "</tr>")
    rows.append("</table>")
    parts.append("<h2>The worst run of each state</h2>" + "".join(rows))
    worst = os.path.join(d, "worst_run", "trajectory.csv")
    if os.path.exists(worst):  # sweep flies its worst run again with a log (largest position ISE, or the first failure)
        parts.append("<h2>The worst run, flown again with its log</h2>"
                     + time_series([("worst run", load_csv(worst))], inputs=True, div_id="worst"))
    failed = [i for i in range(n) if runs["status"][i] != "ok"]
    if failed:
        parts.append("<h2>Failed runs</h2><ul>" + "".join(
            f"<li>run {int(runs['index'][i])}: {esc(runs['status'][i])} {esc(runs.get('status_reason', [''] * n)[i])}</li>"
            for i in failed[:50]) + "</ul>")
    return name, page(f"quadtrack: campaign {name}", "".join(parts))


def make_page(d):
    if os.path.exists(os.path.join(d, "compare.json")):
        return "compare", compare_page(d)
    if os.path.exists(os.path.join(d, "summary.json")) and os.path.exists(os.path.join(d, "runs.csv")):
        return "sweep", sweep_page(d)
    if os.path.exists(os.path.join(d, "metrics.json")) and os.path.exists(os.path.join(d, "scenario.yaml")):
        return "run", run_page(d)
    raise NotAResult(f"{d}: not a quadtrack run, compare or sweep directory (no metrics.json, compare.json or summary.json)")


MARKER = "<meta name=generator content=\"quadtrack view\">"


def ours_or_absent(path):
    """Only a page this tool wrote (it carries MARKER) is ever replaced."""
    if not os.path.exists(path):
        return True
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return MARKER in f.read(4096)
    except OSError:
        return False


def write(path, text):
    if not ours_or_absent(path):
        raise NotAResult(f"{path} exists and was not written by quadtrack view; not replacing it (choose another --out)")
    tmp = path + ".partial"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("dirs", nargs="+")
    a = ap.parse_args(argv[1:])
    try:
        pages = [(d,) + make_page(d) for d in a.dirs]
        targets = [a.out] if len(pages) == 1 else [a.out] + [os.path.join(d, "view.html") for d in a.dirs]
        for t in targets:  # refuse before writing anything
            if not ours_or_absent(t):
                raise NotAResult(f"{t} exists and was not written by quadtrack view; not replacing it (choose another --out)")
    except (NotAResult, OSError, ValueError, KeyError) as e:
        print(f"view.py: {e}", file=sys.stderr)
        return 2
    if len(pages) == 1:
        write(a.out, pages[0][2][1])
        print(f"wrote {a.out}")
        return 0
    index_dir = os.path.dirname(os.path.abspath(a.out))
    links = []
    for d, kind, (name, text) in pages:
        target = os.path.join(d, "view.html")
        write(target, text)
        links.append(f"<li>{esc(kind)}: <a href=\"{esc(os.path.relpath(os.path.abspath(target), index_dir))}\">{esc(name)}</a>"
                     f" (<code>{esc(d)}</code>)</li>")
    body = ("<h1>quadtrack results</h1><p>Each page is self-contained: it opens from a file, with no network.</p><ul>"
            + "".join(links) + "</ul>")
    # The index has no plots; it still carries the same head so that every page looks alike.
    write(a.out, "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8>" + MARKER + "<title>quadtrack results</title></head><body>\n"
          + body + "\n</body></html>\n")
    print(f"wrote {a.out} and {len(pages)} pages (DIR/view.html)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
