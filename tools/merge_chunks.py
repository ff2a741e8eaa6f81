"""`python3 build.py merge OUT.exr PART.exr ...`: the sample-weighted mean of farm chunks of one frame.

The parts are EXR files ADRRS rendered (`blender -b ... -E ADRRS -f N`, or `build.py render`) with
different `sample_offset`s or seeds; their headers say how many samples each holds. The work is
addon/farm.py's `merge`, the same function a script inside Blender can call. Prints one JSON line (the
output, the parts, the merged sample count and ranges); exit code 1 with the reason when the parts do not
belong together.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "addon"))  # farm.py and exr_file.py: no bpy
import farm  # noqa: E402


def main(argv) -> int:
    parser = argparse.ArgumentParser(prog="build.py merge", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=Path, help="the merged EXR to write")
    parser.add_argument("parts", type=Path, nargs="+", help="the chunks' EXR files")
    args = parser.parse_args(argv)
    try:
        summary = farm.merge(args.out, args.parts)
    except farm.MergeError as error:
        print(error, file=sys.stderr)
        return 1
    print(json.dumps(summary), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
