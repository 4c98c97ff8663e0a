"""docs/conventions.md's rotor numbering table is the presets' own (tools/rotor_table_doc.py renders it from
`quadtrack presets --json` and RotorPy's cited tables): a preset changed without the page fails here."""
import copy
import json
import os
import subprocess
import sys
from pathlib import Path

SOURCE = Path(os.environ.get("QUADTRACK_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BIN = os.environ.get("QUADTRACK_BIN", str(SOURCE / "build" / "bin" / "quadtrack"))
sys.path.insert(0, str(SOURCE / "tools"))

import rotor_table_doc  # noqa: E402


def page_table():
    text = (SOURCE / "docs" / "conventions.md").read_text(encoding="utf-8")
    a, b = text.find(rotor_table_doc.START), text.find(rotor_table_doc.END)
    assert 0 <= a < b, "docs/conventions.md has no rotor-numbering block"
    return text[a + len(rotor_table_doc.START):b]


def test_the_pages_rotor_table_is_the_presets_and_fails_when_they_disagree():
    presets = rotor_table_doc.presets_json(BIN)
    rotorpy = rotor_table_doc.rotorpy_tables()
    assert page_table() == rotor_table_doc.render(presets, rotorpy), \
        "docs/conventions.md's rotor table differs from the presets: run tools/rotor_table_doc.py"
    # Just outside: one rotor's spin flipped, or two rotors swapped, is a different table.
    flipped = copy.deepcopy(presets)
    flipped[-1]["actuator"]["rotors"][0]["direction"] *= -1
    assert rotor_table_doc.render(flipped, rotorpy) != page_table()
    swapped = copy.deepcopy(presets)
    rotors = swapped[0]["actuator"]["rotors"]
    rotors[0], rotors[1] = rotors[1], rotors[0]
    assert rotor_table_doc.render(swapped, rotorpy) != page_table()
    # Every preset is listed, and the layout: x shorthand is among them.
    names = [p["name"] for p in presets]
    assert all(f"`{n}`" in page_table() for n in names)
    assert any(p["actuator"].get("layout") == "x" for p in presets)


def test_the_presets_taken_from_rotorpy_number_and_spin_their_rotors_as_rotorpy_does():
    # Each of them: quadtrack's rotor i sits at RotorPy's hub r_i (within 1e-9 m; RotorPy writes 1/sqrt(2)
    # to 11 digits) with RotorPy's rotor_directions[i].
    presets = {p["name"]: p for p in rotor_table_doc.presets_json(BIN)}
    rotorpy = rotor_table_doc.rotorpy_tables()
    assert set(rotorpy["presets"]) == {"hummingbird", "crazyflie2", "quad450"}
    for name, entry in rotorpy["presets"].items():
        hubs = rotor_table_doc.rotorpy_hubs(entry)
        for i, r in enumerate(presets[name]["actuator"]["rotors"]):
            m = rotor_table_doc.match(r["position_m"], hubs)
            assert m == (f"r{i + 1}", r["direction"]), (name, i + 1, m)


def test_the_reaction_torque_signs_are_the_tables_by_preset():
    # The page says which rotors' drag torque is −c·f_i and which +c·f_i for each preset, rendered from its
    # directions (direction_i·c·f_i): for paper_rotors (the layout: x shorthand) rotors 1 and 3 are −, for
    # crazyflie2 and hummingbird (RotorPy's numbering) rotors 2 and 4, for quad450 rotors 1 and 2.
    presets = rotor_table_doc.presets_json(BIN)
    sentence = rotor_table_doc.torque_sentence(presets)
    assert sentence in page_table()
    for name, minus, plus in (("paper_rotors", "1 and 3", "2 and 4"), ("crazyflie2", "2 and 4", "1 and 3"),
                              ("hummingbird", "2 and 4", "1 and 3"), ("quad450", "1 and 2", "3 and 4")):
        assert f"`{name}` −c·f_i for rotors {minus} and +c·f_i for rotors {plus}" in sentence, name
    # Just outside: one spin flipped moves that rotor to the other sign.
    flipped = copy.deepcopy(presets)
    crazyflie = next(p for p in flipped if p["name"] == "crazyflie2")
    crazyflie["actuator"]["rotors"][0]["direction"] = -1
    assert "`crazyflie2` −c·f_i for rotors 1, 2 and 4 and +c·f_i for rotors 3" in rotor_table_doc.torque_sentence(flipped)
    # The hand-written text around the table claims no rotor numbers of its own (the old sentence's
    # "rotors 1 and 3" held for paper_rotors only).
    text = (SOURCE / "docs" / "conventions.md").read_text(encoding="utf-8")
    outside = text.replace(page_table(), "")
    assert "for rotors 1 and 3" not in outside


def test_layout_plus_spins_its_rotors_as_layout_x_does():
    # What the page says of the plus shorthand, from the plant's own tables.
    import quadtrack

    spins = {}
    for layout in ("x", "plus"):
        s = quadtrack.load_scenario({"name": "l", "plant": {"actuator": {"mode": "rotors", "layout": layout}}},
                                    require_reference=False)
        spins[layout] = quadtrack.Controller(s)._core.rotor_table()[1]
    paper = next(p for p in rotor_table_doc.presets_json(BIN) if p["name"] == "paper_rotors")
    assert spins["plus"] == spins["x"] == [r["direction"] for r in paper["actuator"]["rotors"]]
