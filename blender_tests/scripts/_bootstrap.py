"""Shared start of the in-Blender scripts: make the core importable and report results."""
import json
import sys


def add_core_to_path():
    """Inside a Blender binary: the venv's site-packages after Blender's own paths (tools/core_path.py)."""
    from tools.core_path import add_core_to_path as add
    add()


def script_args():
    return sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]


def loaded_embree_libraries():
    with open("/proc/self/maps") as maps:
        return sorted({line.split()[-1] for line in maps if "libembree" in line})


def report(**result):
    print("ADRRS_RESULT " + json.dumps(result), flush=True)
