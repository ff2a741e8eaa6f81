"""The instruction-count benchmark (core/benchmarks/bench_instructions.py): its reading of callgrind's
output format on a hand-written file whose totals are known, and its quick run end to end (two real
renders under valgrind), so a misread file or a per-sample figure taken from the wrong counter shows here
rather than as a wrong number in DESIGN.md."""
import json
import os
import shutil
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCHMARKS))
import bench_instructions  # noqa: E402

# Two objects, the core's defined first in a call line (cob=), a call whose inclusive cost (1000) must
# not count again, compressed positions (+1, *) and an object referred to by its id alone.
CALLGRIND = """\
# callgrind format
version: 1
positions: line
events: Ir

ob=(1) /usr/lib/x86_64-linux-gnu/libm.so.6
fl=(1) ???
fn=(1) sincosf
0 7

ob=(2) /venv/site-packages/embreex.libs/libembree4-4aef3270.so.4
fn=(2) 0x16e0230
0 100
+1 20
cob=(3) /venv/site-packages/adrrs_core/_core.cpython-311-x86_64-linux-gnu.so
cfn=(3) filter
calls=2 0
0 1000

ob=(3)
fn=(3)
* 300
fn=(4) trace
0 50
calls=1 0
0 5000
+2 4
ob=(1)
fn=(1)
0 3
"""


def test_callgrind_file_is_read_per_object_without_inclusive_call_costs():
    totals = bench_instructions.instructions_by_object(CALLGRIND)
    assert totals == {"other": 10, "embree": 120, "core": 354}


@pytest.mark.skipif(os.environ.get("ADRRS_SANITIZED") == "1",
                    reason="valgrind cannot run the AddressSanitizer build")
def test_quick_run_counts_both_the_core_and_embree(tmp_path):
    if not shutil.which("valgrind"):
        if os.environ.get("CI"):
            pytest.fail("valgrind is not installed (.ci/run installs it)")
        pytest.skip("valgrind is not installed")
    assert bench_instructions.main(["--quick", "--out", str(tmp_path)]) == 0
    (r,) = json.loads((tmp_path / "bench_instructions.json").read_text())["results"]
    assert (r["scene"], r["mode"], r["pixels"]) == ("cornell_box", "classic", 32 * 32)
    parts = sum(r[f"{p}_per_sample"] for p in bench_instructions.PARTS)
    assert abs(r["instructions_per_sample"] - parts) < 1e-6 * parts
    # Measured 6,900 in the core and 5,270 in Embree per sample, 5.15 rays: each part is real work, and
    # a camera sample casts its camera ray at least (the box is closed: every path goes on past it).
    assert r["core_per_sample"] > 1000 and r["embree_per_sample"] > 1000
    assert abs(r["other_per_sample"]) < 0.1 * r["instructions_per_sample"]
    assert 2.0 < r["rays_per_sample"] < 20.0 and r["paths_per_sample"] == 1.0
    assert 300 < r["embree_per_sample"] / r["rays_per_sample"] < 5000
