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


class Checks:
    """The named checks of a *_checks.py script: `@checks.add` registers a function f(tmp) -> dict, and
    `checks.run()` calls the one the command line names (CHECK TMPDIR) and reports its facts."""

    def __init__(self):
        self.functions = {}

    def add(self, fn):
        self.functions[fn.__name__] = fn
        return fn

    def run(self):
        import bpy
        name, tmp = script_args()[:2]
        report(blender=bpy.app.version_string, blender_version=list(bpy.app.version), **self.functions[name](tmp))
