"""The words a generated page uses to judge or quantify, each computed from the data by one predicate.

A status word, a quantifier ("every", "most", "some", "none"), a verdict on a target: a template never
writes one by hand. It calls a function of this module (tools/render_page.py hands them to every
template as globals), which decides the word from the numbers and prints the numbers beside it, so a
reader can check the word against them. tests/outputs/test_claims.py calls each one with a case just
inside and just outside its edge, and scans every template for quantifiers written by hand.

outcome() is the Python side of metrics.hpp's outcome_words(), the one vocabulary of a run's outcome
(docs/conventions.md, "Outcomes"); the test holds the two equal on real runs.
"""

import math

REGISTRY = {}


def claim(fn):
    """Registers a predicate: the templates see it under its own name."""
    REGISTRY[fn.__name__] = fn
    return fn


@claim
def outcome(status, settled, observed, max_error_m, tolerance_m=0.0):
    """A run's outcome in the one vocabulary: its failure status, else `settled`, `settling not observed`
    or `bounded, not settled (max error X m)`, X to three digits or as many more as it takes to show it
    above the tolerance. Never a bare "ok": that says the run ended, not that it tracked."""
    if status != "ok":
        return status
    if settled:
        return "settled"
    if not observed:
        return "settling not observed"
    for digits in range(3, 18):
        text = "%.*g" % (digits, max_error_m)
        if float(text) > tolerance_m:
            break
    return "bounded, not settled (max error %s m)" % text


@claim
def run_outcome(metrics):
    """outcome() of a metrics.json (its `outcome` when it has one: the binary's own words)."""
    if "outcome" in metrics:
        return metrics["outcome"]
    s = metrics.get("settled")
    if not isinstance(s, dict) or not all(k in s for k in ("settled", "observed", "max_position_error_m")):
        # A metrics.json from before the settling verdict: what is known, and that the rest is not.
        return metrics["status"] if metrics["status"] != "ok" else "ended ok, settling not recorded"
    return outcome(metrics["status"], s["settled"], s["observed"], s["max_position_error_m"], s.get("tolerance_m", 0.0))


@claim
def how_often(holds, of):
    """How many of the counted cases a verdict holds in: "every" (all of them, at least one), "most"
    (more than half), "some" (at least one, at most half), "none"; "no case counted" when there is none.
    The caller prints `holds` and `of` beside it."""
    if of == 0:
        return "no case counted"
    if holds == of:
        return "every"
    if holds == 0:
        return "none"
    return "most" if 2 * holds > of else "some"


@claim
def count_of(holds, of):
    """`holds of of (word)`: the count and its quantifier, e.g. "28 of 36 (most)"."""
    return "%d of %d (%s)" % (holds, of, how_often(holds, of))


@claim
def share_phrase(fraction):
    """The share of a run a condition held for, as words with the number: "on 10 % of the steps (a
    minority)", "on 60 % … (most)", "on every step", "on no step"."""
    if fraction <= 0:
        return "on no step"
    if fraction >= 1:
        return "on every step"
    pct = "%.0f %%" % (100 * fraction) if fraction >= 0.01 else "%.2g %%" % (100 * fraction)
    return "on %s of the steps (%s)" % (pct, "most" if fraction > 0.5 else "a minority")


@claim
def within(value, limit):
    """Whether a measured value meets a "at most" target, with both numbers: "met (2,320 ≤ 5,000)" or
    "**missed** (6,000 > 5,000)". Each number has two significant digits of the smaller one (whole numbers
    from 10 up), and more while two different values would print the same, so the printed numbers never
    contradict the word ("met (0.22 ≤ 0.47)", "**missed** (0.2204 > 0.2203)", never "missed (0 > 0)")."""
    finite = [abs(x) for x in (value, limit) if math.isfinite(x)]
    small = (min(finite) or max(finite)) if finite else 0.0
    decimals = max(0, 1 - math.floor(math.log10(small))) if small > 0 else 0
    text = lambda x: "{:,.{}f}".format(x, decimals)
    while value != limit and text(value) == text(limit) and decimals < 1100:  # two doubles differ by the 1075th decimal
        decimals += 1
    v, lim = text(value), text(limit)
    return "met (%s ≤ %s)" % (v, lim) if value <= limit else "**missed** (%s > %s)" % (v, lim)


@claim
def all_met(flags):
    """The verdict over several targets: "every target is met (N of N)", else "N of M targets are met"."""
    flags = list(flags)
    met = sum(1 for f in flags if f)
    if flags and met == len(flags):
        return "every target is met (%d of %d)" % (met, len(flags))
    return "%d of %d targets are met" % (met, len(flags))
