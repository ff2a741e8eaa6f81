"""Where a Blender binary finds the render core during development: the venv's site-packages, named by
$ADRRS_SITE_PACKAGES (build.py and the tests set it), appended *after* Blender's own paths so Blender
keeps its numpy while adrrs_core and embreex are found. (An installed add-on needs none of this: it
carries its wheels.)"""
import os
import sys


def add_core_to_path():
    site_packages = os.environ.get("ADRRS_SITE_PACKAGES")
    if site_packages and site_packages not in sys.path:
        sys.path.append(site_packages)
