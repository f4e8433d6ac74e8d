"""argparse types shared by the project's command lines, so a bad value is
refused at the edge with a line that names the option (argparse prints
``argument --episodes: must be a whole number >= 1, got 0`` and exits 2)
instead of failing later inside the code with a message about something else.
Paths come back as the text given (what the commands wrote before).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path


def int_at_least(lo: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number >= {lo}, got {text!r}") from None
        if value < lo:
            raise argparse.ArgumentTypeError(f"must be a whole number >= {lo}, got {value}")
        return value

    parse.__name__ = f"whole number >= {lo}"
    return parse


def number(lo: float | None = None, hi: float | None = None, lo_open: bool = False, hi_open: bool = False):
    """A finite float in [lo, hi] (open ends where asked)."""
    lo_s = "" if lo is None else (f"> {lo:g}" if lo_open else f">= {lo:g}")
    hi_s = "" if hi is None else (f"< {hi:g}" if hi_open else f"<= {hi:g}")
    rule = " and ".join(s for s in (lo_s, hi_s) if s) or "finite"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number ({rule}), got {text!r}") from None
        ok = math.isfinite(value)
        if ok and lo is not None:
            ok = value > lo if lo_open else value >= lo
        if ok and hi is not None:
            ok = value < hi if hi_open else value <= hi
        if not ok:
            raise argparse.ArgumentTypeError(f"must be a number {rule}, got {text}")
        return value

    parse.__name__ = f"number {rule}"
    return parse


def existing_file(text: str) -> str:
    p = Path(text)
    if not p.is_file():
        raise argparse.ArgumentTypeError(f"no such file: {text}" if not p.exists() else f"not a file: {text}")
    return text


def signing_key_file(text: str) -> bytes:
    """A MAVLink signing key file (64 hex characters, as a mission's signing_key): the key's bytes."""
    import re

    existing_file(text)
    try:
        hexkey = Path(text).read_text().strip()
    except (OSError, UnicodeDecodeError) as e:
        raise argparse.ArgumentTypeError(f"{text}: cannot read it ({e})") from e
    if not re.fullmatch(r"[0-9a-fA-F]{64}", hexkey):
        raise argparse.ArgumentTypeError(f"{text} must hold 64 hex characters (a 32-byte key)")
    return bytes.fromhex(hexkey)


def new_file(text: str) -> str:
    """A file to create that must not exist yet (a key is never overwritten)."""
    writable_output(text)
    if Path(text).exists():
        raise argparse.ArgumentTypeError(f"{text} exists already: give a new file name (a key is never overwritten)")
    return text


def existing_dir(text: str) -> str:
    p = Path(text)
    if not p.is_dir():
        raise argparse.ArgumentTypeError(f"no such directory: {text}" if not p.exists() else f"not a directory: {text}")
    return text


def onnx_policy(text: str) -> str:
    """An ONNX file onnxruntime loads (the content checked here, not deep in a command)."""
    from .policy import OnnxPolicy, PolicyError

    existing_file(text)
    try:
        OnnxPolicy(text)
    except PolicyError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def run_dir(text: str, need: tuple[str, ...] = ("settings.json", "samples.csv")) -> str:
    """A run directory ``companion run`` wrote (settings.json and samples.csv)."""
    p = Path(existing_dir(text))
    missing = [n for n in need if not (p / n).is_file()]
    if missing:
        raise argparse.ArgumentTypeError(f"{text}: not a run directory of `companion run` (no {' or '.join(missing)})")
    return text


def run_log(text: str) -> str:
    """A run directory with its samples.csv (all that reading the log needs)."""
    return run_dir(text, ("samples.csv",))


def writable_output(text: str) -> str:
    """A file to write: its folder exists or can be made, and it is not a directory."""
    p = Path(text)
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a directory; give a file name")
    parent = p.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f"cannot create {text}: {parent} is not a directory")
    return text
