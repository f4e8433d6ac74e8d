# PlatformIO pre-build script: generate the MAVLink C headers from
# protocol/asv.xml with pymavlink's mavgen (as the CMake build does).
# pymavlink is pinned and never installed here: a build that pip-installs
# fails offline, behind a proxy or with an externally managed Python, and an
# unpinned generator can change the headers under the firmware.
import os
import subprocess
import sys

Import("env")  # noqa: F821 (SCons)

PYMAVLINK = "2.4.50"
root = env.subst("$PROJECT_DIR")  # noqa: F821
out = os.path.join(env.subst("$BUILD_DIR"), "mavlink")  # noqa: F821
try:
    from importlib.metadata import version

    have = version("pymavlink")
except Exception:  # not installed
    have = None
if have != PYMAVLINK:
    sys.stderr.write(
        f"pymavlink {PYMAVLINK} is needed in PlatformIO's Python ({sys.executable}), found {have or 'none'}:\n"
        f"  {sys.executable} -m pip install pymavlink=={PYMAVLINK}\n"
    )
    env.Exit(1)  # noqa: F821
subprocess.check_call([sys.executable, os.path.join(root, "tools", "gen_mavlink.py"), "--lang", "C", "--out", out])
env.Append(CPPPATH=[out, os.path.join(out, "asv")])  # noqa: F821
