"""Reading quadtrack's result files for the page tools (view.py, animate.py).

Every problem is a safeio.BadInput whose message names the file and what is wrong with it (a missing or
empty file, text that is not UTF-8, JSON that does not parse or lacks a key of the shape a page reads, a
CSV without a column, a row with the wrong number of fields or a cell that is not a finite number, with
its line and column), raised before any output is written."""
import csv
import json
import math
import os
import stat

from safeio import BadInput

STATES = ["x", "y", "z", "phi", "theta", "psi"]
# The columns of trajectory.csv (src/io/outputs.cpp, trajectory_csv_header()) that every page and the
# animation read; the others (inputs, disturbances, saturation) are drawn when present.
TRAJECTORY_REQUIRED = ["t"] + STATES + [s + "_ref" for s in STATES]


def kind_name(value):
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null",
            int: "a number", float: "a number"}.get(type(value), type(value).__name__)


def is_number(v, null_ok=False):
    if v is None:
        return null_ok
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def directory(d):
    """`d` must be an existing directory."""
    try:
        st = os.stat(d)
    except FileNotFoundError:
        raise BadInput(f"{d}: no such directory") from None
    except OSError as e:
        raise BadInput(f"{d}: cannot be read: {e.strerror}") from None
    if not stat.S_ISDIR(st.st_mode):
        raise BadInput(f"{d}: not a directory (expected a quadtrack result directory)")


def out_folder(out):
    """The folder an --out goes into must exist (nothing creates it)."""
    if not os.path.basename(os.fspath(out)):
        raise BadInput(f"--out {out}: expected a file name, not a directory")
    folder = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(folder):
        raise BadInput(f"--out {out}: its folder {folder} does not exist (create it first)")


def regular_file(path):
    """`path` must be a non-empty regular file (never a FIFO or a device: a read of those could block)."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise BadInput(f"{path}: no such file") from None
    except OSError as e:
        raise BadInput(f"{path}: cannot be read: {e.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise BadInput(f"{path}: is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise BadInput(f"{path}: not a regular file")
    if st.st_size == 0:
        raise BadInput(f"{path}: empty file")


def read_text(path):
    regular_file(path)
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except UnicodeDecodeError as e:
        raise BadInput(f"{path}: not UTF-8 text (byte {e.start})") from None
    except OSError as e:
        raise BadInput(f"{path}: cannot be read: {e.strerror}") from None
    if not text.strip():
        raise BadInput(f"{path}: empty file (only white space)")
    return text


def read_json(path):
    text = read_text(path)
    try:
        return json.loads(text)
    except ValueError as e:
        raise BadInput(f"{path}: not valid JSON: {e}") from None
    except RecursionError:
        raise BadInput(f"{path}: not valid JSON: nested too deeply") from None


def json_object(path, value, where=""):
    if not isinstance(value, dict):
        raise BadInput(f"{path}: {where or 'the file'}: expected a JSON object, found {kind_name(value)}")
    return value


def need(path, obj, key, check, expected, where=""):
    """obj[key], which must pass check(); else a BadInput naming the key and what was expected."""
    name = f"{where}{key}"
    if key not in obj:
        raise BadInput(f"{path}: no key \"{name}\" (expected {expected})")
    value = obj[key]
    if not check(value):
        raise BadInput(f"{path}: \"{name}\" is {kind_name(value)}, expected {expected}")
    return value


def per_state_numbers(path, obj, key, where=""):
    """obj[key] must be an object with a number (or null, JSON's NaN) for each of the six states."""
    value = need(path, obj, key, lambda v: isinstance(v, dict), "an object of numbers per state", where)
    for s in STATES:
        need(path, value, s, lambda v: is_number(v, null_ok=True), "a number", f"{where}{key}.")
    return value


def number_list(n, kind=is_number):
    return lambda v: isinstance(v, list) and len(v) == n and all(kind(x) for x in v)


def read_csv(path, required=(), numeric=lambda name: True, empty_ok=lambda name, row: False, number=float):
    """Columns of a CSV file as {name: [values]}; cells of the `numeric` columns become number(float(cell))
    and must be finite (an empty one is None where empty_ok(name, row) allows it; `row` is the row's
    {name: text}); the other cells stay text. Every row has the header's number of fields; there is at
    least one row; the `required` columns are there."""
    regular_file(path)
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if not header or not any(h.strip() for h in header):
                raise BadInput(f"{path}: no header line")
            missing = [c for c in required if c not in header]
            if missing:
                raise BadInput(f"{path}: no column {', '.join(repr(c) for c in missing)} in its header")
            if len(set(header)) != len(header):
                twice = sorted({h for h in header if header.count(h) > 1})
                raise BadInput(f"{path}: column {', '.join(repr(c) for c in twice)} appears twice in its header")
            is_numeric = [numeric(h) for h in header]
            cols = [[] for _ in header]
            n = 0
            for row in reader:
                if not row:
                    continue  # a blank line
                n += 1
                where = f"line {reader.line_num} (row {n})"
                if len(row) != len(header):
                    raise BadInput(f"{path}: {where}: {len(row)} fields, but the header has {len(header)}")
                for k, cell in enumerate(row):
                    if not is_numeric[k]:
                        cols[k].append(cell)
                        continue
                    try:
                        v = float(cell)
                    except ValueError:
                        v = None
                    if v is None and cell == "" and empty_ok(header[k], dict(zip(header, row))):
                        cols[k].append(None)
                        continue
                    if v is None or not math.isfinite(v):
                        raise BadInput(f"{path}: {where}, column {header[k]!r}: {cell!r} is not a finite number")
                    cols[k].append(number(v))
    except UnicodeDecodeError as e:
        raise BadInput(f"{path}: not UTF-8 text (byte {e.start})") from None
    except csv.Error as e:
        raise BadInput(f"{path}: not a CSV file: {e}") from None
    except OSError as e:
        raise BadInput(f"{path}: cannot be read: {e.strerror}") from None
    if n == 0:
        raise BadInput(f"{path}: no rows (only the header)")
    return dict(zip(header, cols))


def read_trajectory(path, number=float):
    """A trajectory.csv of `quadtrack run`: every column numeric, the state, reference and time columns
    present, time never decreasing."""
    d = read_csv(path, required=TRAJECTORY_REQUIRED, number=number)
    t = d["t"]
    for i in range(1, len(t)):
        if t[i] < t[i - 1]:
            raise BadInput(f"{path}: line {i + 2} (row {i + 1}), column 't': {t[i]} is before the row above ({t[i - 1]})")
    return d
