"""The throughput benchmark (core/benchmarks/bench_rays.py) end to end on its quick setting: every limit
and rate it reports is measured (positive, and the ratios are the rates' quotients), so a broken replay
or a rate computed from the wrong counter shows here rather than as a wrong README number."""
import json
import sys
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCHMARKS))
import bench_rays  # noqa: E402


def test_quick_throughput_run_reports_every_rate(tmp_path):
    assert bench_rays.main(["--quick", "--no-mitsuba", "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "bench_rays.json").read_text())
    (scene,) = result["scenes"]
    assert scene["scene"] == "cornell_box" and scene["triangles"] == 24 and result["roulette"] == "classic"
    rates = ("tracer_rays_per_second", "tracer_samples_per_second", "raw_single_rays_per_second",
             "raw_packet_rays_per_second")
    assert all(scene[k] > 0 for k in rates)
    assert scene["recorded_rays"] >= 500_000  # the recording render cast at least what it kept
    assert abs(scene["tracer_over_raw_packets"] - scene["tracer_rays_per_second"] /
               scene["raw_packet_rays_per_second"]) < 1e-9
    # A camera sample casts at least its camera ray: samples/s can never exceed rays/s.
    assert scene["tracer_samples_per_second"] < scene["tracer_rays_per_second"]
    assert scene["mitsuba_samples_per_second"] is None and scene["samples_over_mitsuba"] is None
