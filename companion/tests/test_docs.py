"""The documents cannot drift from the code they describe."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def wiring():
    spec = importlib.util.spec_from_file_location("wiring_table", ROOT / "tools" / "wiring_table.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_hardware_wiring_table_matches_the_board_definition():
    w = wiring()
    doc = (ROOT / "docs" / "hardware.md").read_text()
    table = doc.split(w.BEGIN, 1)[1].split(w.END, 1)[0].strip()
    assert table == w.current(), "docs/hardware.md disagrees with firmware/hal/esp32/Board.h: run tools/wiring_table.py --update"


def test_wiring_table_sees_every_port_of_the_board():
    facts = wiring().board_facts((ROOT / "firmware" / "hal" / "esp32" / "Board.h").read_text())
    assert set(facts["uarts"]) == {"Companion", "Echosounder", "Gnss"}
    assert facts["consts"]["PwmFrequencyHz"] == 50
    pins = [u["rx"] for u in facts["uarts"].values()] + [u["tx"] for u in facts["uarts"].values()] + [facts["consts"]["PwmLeftPin"], facts["consts"]["PwmRightPin"]]
    assert len(pins) == len(set(pins)), "two signals on one pin"


def test_every_firmware_parameter_is_documented_with_its_default():
    import re

    src = (ROOT / "firmware" / "lib" / "Control" / "src" / "Vehicle.cpp").read_text()
    params = re.findall(r'\{"([A-Z_]+)", (-?[\d.]+)f, (-?[\d.]+)f, (-?[\d.]+)f, (?:true|false)\}', src)
    assert len(params) >= 24
    doc = (ROOT / "firmware" / "README.md").read_text()
    rows = {line.split("|")[1].strip(): line for line in doc.splitlines() if line.startswith("| `")}
    for name, _lo, _hi, default in params:
        row = next((line for key, line in rows.items() if f"`{name}`" in key), None)
        assert row is not None, f"firmware/README.md: parameter {name} is not documented"
        assert f"{float(default):g}" in row.split("|")[2], f"firmware/README.md: {name} default {default} not in its row"
