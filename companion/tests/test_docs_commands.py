"""Every command the README and docs/*.md show must exist as written.

Commands that need a boat (a serial port) or hours (training) are not run;
their arguments go through the real argument parsers, so a renamed option or
subcommand fails here. Tools must exist and answer --help; make targets must
exist.
"""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PREFIXES = ("companion ", "python -m training ", "tools/", "python hil_tests/", "make ")


def commands():
    found = []
    for doc in DOCS:
        in_block = False
        for line in doc.read_text().splitlines():
            if line.strip().startswith("```"):
                in_block = not in_block
                continue
            indented = line.startswith("    ") and not line.strip().startswith(("|", "-", "*"))
            text = line.strip()
            if text.startswith("tools/") and not text.split()[0].endswith((".py", ".sh")):
                continue  # a folder in a layout listing, not a command
            if (in_block or indented) and text.startswith(PREFIXES):
                text = text.split("  #")[0].strip()  # drop trailing comments
                found.append((doc.name, text))
            elif not in_block:
                for span in re.findall(r"`([^`]+)`", line):
                    if span.startswith(PREFIXES) and "..." not in span:
                        found.append((doc.name, span.strip()))
    return sorted(set(found))


COMMANDS = commands()


def test_the_docs_show_commands():
    assert len(COMMANDS) > 15


def without_file_checks(parser):
    """The parser with its file-checking argument types off: the docs name files a
    reader has (RUN_DIR, their maps, runs/train/<run>/...) that this checkout may not;
    option names and number rules are what is checked here."""
    from companion import cliargs

    file_types = {cliargs.existing_file, cliargs.existing_dir, cliargs.onnx_policy, cliargs.run_dir, cliargs.run_log, cliargs.writable_output}
    for action in parser._actions:
        if action.__class__.__name__ == "_SubParsersAction":
            for sub in action.choices.values():
                without_file_checks(sub)
        elif action.type in file_types or getattr(action.type, "__name__", "") in ("map_dir", "policy_or_baseline"):
            action.type = None
    return parser


def check_cli(parser, args, doc, cmd):
    parser = without_file_checks(parser)
    subcommands = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction").choices
    if args and args[0].startswith("<"):
        return  # "<command>": a placeholder in prose
    if args == ["--help"]:
        assert parser.format_help()  # renders (a stray % in a help string raises here)
        for sub in subcommands.values():
            sub.format_help()
        return
    if len(args) == 1:  # a subcommand named in prose
        assert args[0] in subcommands, f"{doc}: `{cmd}`: no such subcommand"
        return
    parser.parse_args(args)  # SystemExit (a failure) on a wrong subcommand or option


@pytest.mark.parametrize("doc,cmd", COMMANDS, ids=[f"{d}:{c[:50]}" for d, c in COMMANDS])
def test_documented_command_exists_as_written(doc, cmd):
    args = shlex.split(cmd)
    if cmd.endswith("/"):
        assert (ROOT / cmd).is_dir(), f"{doc}: {cmd} does not exist"
    elif args[0] == "companion":
        from companion.cli import build_parser

        check_cli(build_parser(), args[1:], doc, cmd)
    elif args[:3] == ["python", "-m", "training"]:
        from training.cli import build_parser

        check_cli(build_parser(), args[3:], doc, cmd)
    elif args[0] == "make":
        for target in args[1:]:
            r = subprocess.run(["make", "-n", target], cwd=ROOT, capture_output=True, text=True)
            assert "No rule to make target" not in r.stderr, f"{doc}: make {target}: no such target"
    else:
        script = ROOT / (args[1] if args[0] == "python" else args[0])
        assert script.is_file(), f"{doc}: {script} does not exist"
        r = subprocess.run([sys.executable, str(script), "--help"], cwd=ROOT, capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, f"{doc}: {cmd}: --help failed: {r.stderr[-500:]}"
