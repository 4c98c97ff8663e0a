#!/usr/bin/env python3
"""Render one generated documentation page: a Jinja2 template filled with the numbers of a JSON file.

Usage: render_page.py TEMPLATE DATA.json OUT

Every generated page of quadtrack (docs/RESULTS.md, COMPARISON.md, HINF.md, ROBUSTNESS.md,
PERFORMANCE.md and the results' table2.md, compare.md, l2gain.md) goes through this one script: the
numbers are computed once (by the quadtrack binary or by the campaign script that wrote DATA.json) and
the template under tools/templates/ only places and formats them. Verdict thresholds come in the data
as named constants, so a page prints the threshold it judged with.

OUT is written atomically (a temporary file in the same directory, then a rename). Exit code 0 on
success, 2 for bad arguments or data, 3 when Jinja2 is missing (Debian: apt-get install python3-jinja2).
"""
import json
import math
import os
import sys
import tempfile


def fmt(value, spec="%.4g"):
    """C printf formatting (Python's %-operator follows it), so pages match the C++ numbers digit for digit."""
    if value is None:
        return "—"
    return spec % value


def ratio(a, b):
    return a / b if b else float("nan")


def main(argv):
    if len(argv) != 4:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    template_path, data_path, out_path = argv[1:]
    try:
        import jinja2
    except ImportError:
        print("render_page.py: needs Jinja2 (Debian: apt-get install python3-jinja2)", file=sys.stderr)
        return 3
    try:
        with open(data_path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError) as e:
        print(f"render_page.py: {data_path}: {e}", file=sys.stderr)
        return 2
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(os.path.dirname(os.path.abspath(template_path))),
        undefined=jinja2.StrictUndefined,  # a key the data lacks is an error, never an empty cell
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["f"] = fmt
    env.globals.update(ratio=ratio, isnan=math.isnan, abs=abs, max=max, min=min)
    try:
        text = env.get_template(os.path.basename(template_path)).render(**data)
    except jinja2.UndefinedError as e:
        print(f"render_page.py: {data_path} lacks a key that {template_path} uses: {e.message}", file=sys.stderr)
        return 2
    except jinja2.TemplateError as e:
        where = f"{e.filename}:{e.lineno}: " if getattr(e, "lineno", None) else f"{template_path}: "
        print(f"render_page.py: {where}{e}", file=sys.stderr)
        return 2
    out_dir = os.path.dirname(os.path.abspath(out_path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(out_path) + ".", dir=out_dir)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, out_path)
    except BaseException:
        os.unlink(tmp)
        raise
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
