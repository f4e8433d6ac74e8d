"""The one import site of the boat's MAVLink dialect (protocol/asv.xml).

The Python module is generated from the XML by pymavlink's mavgen on first
use and cached under ``$XDG_CACHE_HOME/asv-companion/`` (keyed by the XML's
hash), so the XML stays the single source and no generated code is
committed. The dialect is chosen here explicitly, never through pymavlink's
``MAVLINK20`` / ``MAVLINK_DIALECT`` environment variables.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import io
import os
import shutil
import sys
from functools import lru_cache
from pathlib import Path
from types import ModuleType

XML_NAME = "asv.xml"


def dialect_xml() -> Path:
    """protocol/asv.xml of this checkout (the companion runs from the repository)."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        candidate = parent / "protocol" / XML_NAME
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"protocol/{XML_NAME} not found above {here}; run the companion from a checkout of the repository")


def cache_dir() -> Path:
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "asv-companion"


def generate(xml: Path, out_dir: Path) -> Path:
    """Run mavgen (Python3, MAVLink 2) on ``xml`` into ``out_dir``; returns the module path."""
    import pymavlink
    from pymavlink.generator import mavgen

    shipped = Path(pymavlink.__file__).parent / "dialects" / "v20"
    stage = out_dir / "xml"
    stage.mkdir(parents=True, exist_ok=True)
    for name in ("common.xml", "standard.xml", "minimal.xml"):
        shutil.copy(shipped / name, stage / name)
    shutil.copy(xml, stage / XML_NAME)
    module = out_dir / "asv.py"
    tmp = out_dir / f".asv.{os.getpid()}.py"
    opts = mavgen.Opts(str(tmp), wire_protocol="2.0", language="Python3", validate=True)
    log = io.StringIO()
    with contextlib.redirect_stdout(log):  # mavgen narrates every step
        ok = mavgen.mavgen(opts, [str(stage / XML_NAME)])
    if not ok:
        raise RuntimeError(f"mavgen failed on {xml}:\n{log.getvalue()}")
    tmp.replace(module)  # atomic: concurrent processes never import a half-written module
    return module


@lru_cache(maxsize=None)
def load(xml: str | None = None) -> ModuleType:
    """The generated dialect module (``asv``), generating it if needed."""
    path = Path(xml) if xml else dialect_xml()
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    out = cache_dir() / digest
    module = out / "asv.py"
    if not module.exists():
        generate(path, out)
    spec = importlib.util.spec_from_file_location(f"asv_dialect_{digest}", module)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod
