"""`python3 build.py stress`: the long stress battery (core/tests/stress_cases.py, size "long"), each case in
its own Python process so that its peak memory is its own. Prints a table (case, result, seconds, peak
memory, what it measured), writes out/stress.json, and exits non-zero if any case failed."""
import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TESTS = ROOT / "core" / "tests"
sys.path.insert(0, str(TESTS))

MAX_SECONDS = 300  # per case, on top of the bounds each case asserts

RUN_ONE = """
import json, sys, traceback
sys.path.insert(0, {tests!r})
from stress_cases import CASES, peak_rss_mib
try:
    result = CASES[{name!r}]({size!r})
    print("STRESS_RESULT " + json.dumps({{"ok": True, "result": result, "peak_rss_mib": peak_rss_mib()}}, default=str))
except Exception as error:
    traceback.print_exc()
    print("STRESS_RESULT " + json.dumps({{"ok": False, "error": f"{{type(error).__name__}}: {{error}}",
                                          "peak_rss_mib": peak_rss_mib()}}))
"""


def main(argv=None) -> int:
    from stress_cases import CASES
    from tqdm import tqdm

    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--size", choices=("fast", "long"), default="long")
    parser.add_argument("--cases", nargs="+", default=sorted(CASES), choices=sorted(CASES))
    parser.add_argument("--out", type=Path, default=ROOT / "out")
    args = parser.parse_args(argv)
    rows = {}
    for name in tqdm(args.cases, desc="stress", unit="case"):
        t0 = time.monotonic()
        proc = subprocess.run([sys.executable, "-c", RUN_ONE.format(tests=str(TESTS), name=name, size=args.size)],
                              capture_output=True, text=True, cwd=ROOT, timeout=1800)
        lines = [line for line in proc.stdout.splitlines() if line.startswith("STRESS_RESULT ")]
        if lines:
            row = json.loads(lines[-1][len("STRESS_RESULT "):])
        else:  # the process died: a crash is the worst result
            row = {"ok": False, "error": f"process exited {proc.returncode} without a result: {proc.stderr[-800:]}",
                   "peak_rss_mib": None}
        row["seconds"] = time.monotonic() - t0
        if row["ok"] and row["seconds"] > MAX_SECONDS:
            row["ok"], row["error"] = False, f"took {row['seconds']:.0f} s (bound {MAX_SECONDS} s)"
        rows[name] = row
        status = "ok" if row["ok"] else "FAILED"
        peak = f"{row['peak_rss_mib']:.0f} MiB" if row.get("peak_rss_mib") else "?"
        tqdm.write(f"{name:30s} {status:6s} {row['seconds']:7.1f} s {peak:>9s}  "
                   f"{json.dumps(row.get('result', row.get('error')), default=str)[:160]}")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "stress.json").write_text(json.dumps({"size": args.size, "cases": rows}, indent=1, default=str))
    failed = [n for n, r in rows.items() if not r["ok"]]
    print(f"stress ({args.size}): {len(rows) - len(failed)} of {len(rows)} cases passed" +
          (f"; failed: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
