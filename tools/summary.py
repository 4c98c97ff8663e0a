#!/usr/bin/env python3
"""The terminal summary that ends scripts/reproduce.sh: summary.py RESULTS_DIR

One line per claim of the paper, its verdict in our reproduction and, where `quadtrack sensitivity` ran,
how many of the open-setting configurations it holds under; then where the pages and figures are.
Reads RESULTS_DIR/report.json and RESULTS_DIR/sensitivity/sensitivity.json (both written by the commands
before it); prints nothing it cannot read."""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import claims as words  # noqa: E402

CLAIMS = [
    ("tracking", "(a) excellent tracking on the helix, disturbances on all six DOF"),
    ("xy_integral", "(b) null x, y error under sustained x, y disturbances, also with ω3 = 0"),
    ("z_offset", "(c) with ω3 = 0 the altitude keeps a constant offset"),
    ("angle_offsets", "(d) with ω3 = 0 the Euler angles keep steady-state errors"),
    ("compensation", "(e) with ω3 = 0 the φ, θ references are increased to compensate"),
]
STATES = ["x", "y", "z", "φ", "θ", "ψ"]


def load(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def how_often(holds, of):
    """The quantifier of tools/claims.py with its count: "every (14 of 14) configuration counted"."""
    return f"{words.how_often(holds, of)} ({holds} of {of}) of the configurations counted"


# A like-for-like φ, θ ratio below this says H2's shape is the metric's (SENSITIVITY.md.j2, "Like for like").
LIKE_FOR_LIKE_LIMIT = 1.5


def main(d):
    report = load(os.path.join(d, "report.json"))
    sens = load(os.path.join(d, "sensitivity", "sensitivity.json"))
    if report is None:
        print(f"summary.py: no {d}/report.json (did `quadtrack reproduce` run?)", file=sys.stderr)
        return 1
    print("\nThe paper's claims in this reproduction (details: docs/RESULTS.md; under other readings of what the "
          "paper leaves open: docs/SENSITIVITY.md)")
    claims = report["helix"]["claims"]
    by_key = {c["key"]: c for c in sens["claims"]} if sens else {}
    for key, text in CLAIMS:
        line = f"  {text}: {'yes' if claims[key]['agrees'] else 'NO'}"
        if key in by_key:
            c = by_key[key]
            line += f"; holds under {how_often(c['holds'], c['of'])}"
        print(line)
    disc = report["circle"].get("discussion")
    if disc:
        for r in disc["rows"]:
            i = r["state"]
            line = (f"  Table 2 {STATES[i]}: paper ratio {r['paper']:.3f}, ours {r['headline']:.3f} "
                    f"(nominal {r['nominal']:.3f}): agrees {r['agreement']}")
            if sens:
                g = sens["ranges"][i]
                line += f"; our range {g['min']:.3f}–{g['max']:.3f}, agrees under {how_often(g['agree'], g['of'])}"
            print(line)
    if sens:
        fit = [h for h in sens["hypotheses"] if h["distance_all"] is not None and h["distance_all"] <= sens["fit_threshold"]]
        best = min((h for h in sens["hypotheses"] if h["distance_phi_theta"] is not None),
                   key=lambda h: h["distance_phi_theta"])
        line = (f"  φ/θ 2–3× of the paper: {len(fit)} hypotheses reproduce all six ratios within 25 %; closest in φ, θ: "
                f"{best['id']} (φ {best['result']['ratio'][3]:.2f}, θ {best['result']['ratio'][4]:.2f})")
        # The page's caveat, from the same data: scored alike (both against the raw angles, or both without
        # the prefilter), does the shape survive?
        alike = {h["id"]: h for h in sens["hypotheses"] if h["id"] in ("H1+H2", "H8") and h["distance_all"] is not None}
        if "H2" in best["id"].split("+") and len(alike) == 2:  # H2 alone or in a pair: its shape
            top = max(h["result"]["ratio"][i] for h in alike.values() for i in (3, 4))
            if top < LIKE_FOR_LIKE_LIMIT:
                line += (f", but only because the two structures are then scored against different setpoints: scored "
                         f"alike (H1+H2, H8) no φ, θ ratio exceeds {top:.2f} (docs/SENSITIVITY.md, \"Like for like\")")
            else:
                line += f"; scored alike (H1+H2, H8) a φ or θ ratio stays at {top:.2f}"
        print(line)
    print(f"\nResults: {d}/ (RESULTS.md, figures/, one directory per run; l2gain/, compare/, robustness/, "
          f"rotor_flight/, constrained_mpc/, yaw_tracking/, sensitivity/). Interactive pages, offline: {d}/report.html. "
          f"Pages: docs/RESULTS.md and the pages it links.")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__.splitlines()[0], file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
