#!/usr/bin/env python3
"""Generate the dialect's C headers and Python module with pymavlink's mavgen (offline).

    tools/gen_mavlink.py --lang C --out build/mavlink/c
    tools/gen_mavlink.py --lang Python3 --out build/mavlink/python

mavgen resolves <include> relative to the XML, so protocol/asv.xml is copied
next to the definitions pymavlink ships (common.xml, standard.xml,
minimal.xml) in a staging folder first. The output is build output: it is
never committed.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DIALECT = ROOT / "protocol" / "asv.xml"


def generate(lang: str, out: Path) -> Path:
    import pymavlink
    from pymavlink.generator import mavgen

    if lang == "Python3":
        sys.path.insert(0, str(ROOT / "companion"))
        from companion.dialect import generate as generate_python

        return generate_python(DIALECT, out).parent

    shipped = Path(pymavlink.__file__).parent / "dialects" / "v20"
    stage = out / "xml"
    stage.mkdir(parents=True, exist_ok=True)
    for name in ("common.xml", "standard.xml", "minimal.xml"):
        shutil.copy(shipped / name, stage / name)
    shutil.copy(DIALECT, stage / DIALECT.name)
    opts = mavgen.Opts(str(out), wire_protocol="2.0", language=lang, validate=True)
    if not mavgen.mavgen(opts, [str(stage / DIALECT.name)]):
        raise SystemExit(f"mavgen failed for {DIALECT}")
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--lang", choices=["C", "Python3"], required=True)
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args(argv)
    out = generate(a.lang, a.out)
    print(f"generated {a.lang} for {DIALECT.name} in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
