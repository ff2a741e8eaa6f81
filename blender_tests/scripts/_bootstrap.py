"""Shared start of the in-Blender scripts: make the core importable and report results."""
import json
import os
import sys


def add_core_to_path():
    """Inside a Blender binary: append this project's venv site-packages *after* Blender's own paths, so
    Blender keeps its numpy while adrrs_core and embreex are found."""
    site_packages = os.environ.get("ADRRS_SITE_PACKAGES")
    if site_packages and site_packages not in sys.path:
        sys.path.append(site_packages)


def script_args():
    return sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]


def loaded_embree_libraries():
    with open("/proc/self/maps") as maps:
        return sorted({line.split()[-1] for line in maps if "libembree" in line})


def report(**result):
    print("ADRRS_RESULT " + json.dumps(result), flush=True)
