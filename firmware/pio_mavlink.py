# PlatformIO pre-build script: generate the MAVLink C headers from
# protocol/asv.xml with pymavlink's mavgen (as the CMake build does).
import os
import subprocess
import sys

Import("env")  # noqa: F821 (SCons)

root = env.subst("$PROJECT_DIR")  # noqa: F821
out = os.path.join(env.subst("$BUILD_DIR"), "mavlink")  # noqa: F821
try:
    import pymavlink  # noqa: F401
except ImportError:
    subprocess.check_call([sys.executable, "-m", "pip", "install", "pymavlink"])
subprocess.check_call([sys.executable, os.path.join(root, "tools", "gen_mavlink.py"), "--lang", "C", "--out", out])
env.Append(CPPPATH=[out, os.path.join(out, "asv")])  # noqa: F821
