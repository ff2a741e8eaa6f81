"""Helpers for tests that run inside Blender: the bpy 5.0 module (this venv's Python) and a real
`blender -b` binary (Debian's Blender 3.4). Each Blender runs in a subprocess, so a native crash there is
a test failure, not a dead test run; scripts report one line 'ADRRS_RESULT <json>' on stdout. The scripts
that only build a scene and render it (WORKER_SCRIPTS) run one after another in a long-lived Blender of
each kind (ScriptWorker); the ones about Blender as a process (start-up, install, farm, GUI) get their own."""
from __future__ import annotations

import atexit
import json
import os
import select
import shutil
import site
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from adrrs_core.image_io import read_exr

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from build import blender_env  # noqa: E402  (the one rule for a Blender binary's environment)
SCRIPTS = Path(__file__).resolve().parent / "scripts"

# The Cornell box reference (conftest.cycles_cornell): 128 x 128, Cycles in bpy 5.0 with the reference
# settings, 512 samples (13 s; the comparisons' power with it is stated where they use it), deep bounces
# (our max depth 64 = Cycles' 63 bounces).
CORNELL_SIZE = 128
CORNELL_CYCLES_SAMPLES = 512
MAX_DEPTH = 64


def tile_t(diff, tile=8, reference=None):
    """Per tile x tile block and channel: mean of the per-pixel difference over its standard error.

    Under agreement every pixel's difference has mean 0 whatever the image content, so |t| is about
    N(0, 1) per block once pixels average enough samples. Edges not filling a block are left out.
    Noise-free blocks (a constant background seen by both renderers) have no standard error: the floor
    is then float rounding, 1e-5 of the block's `reference` values (or 1e-6 without a reference)."""
    h, w = (diff.shape[0] // tile) * tile, (diff.shape[1] // tile) * tile
    d = diff[:h, :w].reshape(h // tile, tile, w // tile, tile, -1)
    mean = d.mean(axis=(1, 3))
    se = d.std(axis=(1, 3), ddof=1) / tile
    floor = 1e-6
    if reference is not None:
        ref = np.abs(np.asarray(reference, dtype=np.float64)[:h, :w, :d.shape[-1]])
        floor = np.maximum(1e-6, 1e-5 * ref.reshape(h // tile, tile, w // tile, tile, -1).mean(axis=(1, 3)))
    return mean / np.maximum(se, floor)


def assert_matches_cycles(ours, cycles, t_max=5.0, mean_tolerance=0.01):
    """The Cycles comparisons' statistic: every 8x8 tile and channel within |t| <= t_max (tile_t, with
    noise-free tiles compared to float rounding), and the image means within mean_tolerance."""
    assert ours.shape == cycles.shape and np.isfinite(ours).all()
    t = tile_t(ours[..., :3].astype(np.float64) - cycles[..., :3], reference=cycles[..., :3])
    assert np.abs(t).max() <= t_max, f"max |t| {np.abs(t).max():.2f}; tiles over {t_max}: {(np.abs(t) > t_max).sum()}"
    ratio = ours[..., :3].mean() / cycles[..., :3].mean()
    assert abs(ratio - 1) < mean_tolerance, f"image mean ratio {ratio:.4f}"


def _result(proc: subprocess.CompletedProcess, what: str, ok_codes=(0,)) -> dict:
    lines = [line for line in proc.stdout.splitlines() if line.startswith("ADRRS_RESULT ")]
    if proc.returncode not in ok_codes or not lines:
        raise AssertionError(f"{what} failed (exit {proc.returncode}):\n--- stdout ---\n{proc.stdout[-4000:]}\n"
                             f"--- stderr ---\n{proc.stderr[-4000:]}")
    return json.loads(lines[-1][len("ADRRS_RESULT "):])


def _env(**extra) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    env.update({k: str(v) for k, v in extra.items()})
    return env


# Scripts that build a scene from the factory settings and render or export it, nothing else: Blender's start
# (2-4 s here, most of a small comparison) is paid once per Blender kind for all of them.
WORKER_SCRIPTS = {p.name for p in SCRIPTS.glob("*_vs_cycles.py")} | {"cycles_reference.py", "export_checks.py",
                                                                    "inputs_checks.py", "nodes_in_blender.py"}


class ScriptWorker:
    """One Blender process running scripts/_worker.py: scripts sent to it run in turn, each from the
    factory settings, and their ADRRS_RESULT comes back as from a process of their own. A script that
    fails, hangs or crashes the worker fails its test and the next script gets a new worker."""

    def __init__(self, command: list, env: dict):
        self.log_fd, self.log_path = tempfile.mkstemp(prefix="adrrs-worker-", suffix=".log")
        read_end, write_end = os.pipe()
        self.proc = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=self.log_fd, stderr=subprocess.STDOUT,
                                     env=dict(env, ADRRS_WORKER_REPLIES=str(write_end)), pass_fds=(write_end,),
                                     text=True)
        os.close(write_end)
        self.replies = os.fdopen(read_end)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def run(self, script: str, args, timeout: float, what: str) -> dict:
        log_start = os.lseek(self.log_fd, 0, os.SEEK_END)
        request = {"script": str(SCRIPTS / script), "args": [str(a) for a in args]}
        ready = [self.replies]  # a failed write: the worker is gone, nothing to wait for
        try:
            self.proc.stdin.write(json.dumps(request) + "\n")
            self.proc.stdin.flush()
            ready, _, _ = select.select([self.replies], [], [], timeout)
            line = self.replies.readline() if ready else ""
        except (BrokenPipeError, OSError):
            line = ""
        if not line:
            self.close(kill=not ready)
            state = f"exit {self.proc.returncode}" if ready else f"no reply within {timeout} s"
            raise AssertionError(f"{what} failed in the worker ({state}):\n{self.closed_log[log_start:][-4000:]}")
        reply = json.loads(line)
        results = [ln for ln in reply["stdout"].splitlines() if ln.startswith("ADRRS_RESULT ")]
        if reply["error"] or not results:
            self.close()  # what the failed script left behind is no start for the next one
            raise AssertionError(f"{what} failed:\n--- its output ---\n{reply['stdout'][-4000:]}\n--- error ---\n"
                                 f"{reply['error']}\n--- Blender ---\n{self.closed_log[log_start:][-4000:]}")
        return json.loads(results[-1][len("ADRRS_RESULT "):])

    def close(self, kill: bool = False):
        if self.alive() and kill:
            self.proc.kill()
        if self.alive():
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.replies.close()
        os.close(self.log_fd)
        with open(self.log_path, "rb") as log:
            self.closed_log = log.read().decode(errors="replace")  # for the failure's message
        os.unlink(self.log_path)


_workers: dict = {}


def _worker(kind: str, start) -> ScriptWorker:
    worker = _workers.get(kind)
    if worker is None or not worker.alive() or worker.replies.closed:
        worker = _workers[kind] = start()
    return worker


@atexit.register
def _close_workers():
    for worker in _workers.values():
        if not worker.replies.closed:
            worker.close()


def _run_in_worker(kind: str, start, script: str, args, timeout: float, what: str) -> dict:
    worker = _worker(kind, start)
    try:
        return worker.run(script, args, timeout, what)
    finally:
        if worker.replies.closed:
            _workers.pop(kind, None)


def run_bpy_module(script: str, *args, timeout: float = 600) -> dict:
    """Run a script with this Python, where `import bpy` is Blender 5.0 as a module."""
    what = f"bpy module script {script}"
    if script in WORKER_SCRIPTS:
        return _run_in_worker("bpy5", lambda: ScriptWorker([sys.executable, str(SCRIPTS / "_worker.py")], _env()),
                              script, args, timeout, what)
    proc = subprocess.run([sys.executable, str(SCRIPTS / script), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=_env())
    return _result(proc, what)


def blender_binary() -> str:
    exe = os.environ.get("ADRRS_BLENDER") or shutil.which("blender")
    if not exe:
        message = "no `blender` binary on PATH (Debian: apt-get install blender python3-numpy)"
        if os.environ.get("CI"):
            pytest.fail(message + "; CI must install it")
        pytest.skip(message)
    return exe


def run_blender_binary(script: str, *args, timeout: float = 600, reports_errors: bool = False,
                       core_on_path: bool = True) -> dict:
    """Run a script inside `blender -b`; the core and embreex come from this venv's site-packages.

    reports_errors: the script provokes render errors on purpose; Blender 3.4 then exits with code 1
    after the script finished (a TD's `blender -b` run sees the failure), which is expected here."""
    exe = blender_binary()
    env = dict(blender_env(os.environ), PYTHONPATH=str(ROOT))
    if core_on_path:
        env["ADRRS_SITE_PACKAGES"] = site.getsitepackages()[0]
    what = f"`blender -b` script {script}"
    if script in WORKER_SCRIPTS and core_on_path and not reports_errors:
        command = [exe, "-b", "--factory-startup", "--python", str(SCRIPTS / "_worker.py")]
        return _run_in_worker("blender34", lambda: ScriptWorker(command, env), script, args, timeout, what)
    cmd = [exe, "-b", "--factory-startup", "--python-exit-code", "1", "--python", str(SCRIPTS / script), "--",
           *map(str, args)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    return _result(proc, what, (0, 1) if reports_errors else (0,))


# The two Blenders every add-on test runs in, by the name its parametrisations use.
BLENDERS = {"bpy5": run_bpy_module, "blender34": run_blender_binary}


def render_for_comparison(blender: str, script: str, renderer: str, out, *args, case=None):
    """One side of a *_vs_cycles comparison: `script [case] renderer out *args` in that Blender, and the
    EXR Blender wrote; an ADRRS render must have run as ADRRS and warned of nothing."""
    r = BLENDERS[blender](script, *([case] if case is not None else []), renderer, out, *args)
    if renderer != "cycles":
        assert r["engine"] == "ADRRS" and r["warnings"] == [], r["warnings"]
    return read_exr(out)


def compare_with_cycles(blender: str, script: str, tmp_path, case=None, cycles_samples=256):
    """A 64 x 64 scene script's case (max depth 16) by Cycles (seed 1) and by ours at 512 samples (seed 9),
    through assert_matches_cycles."""
    def render(renderer, samples, seed):
        return render_for_comparison(blender, script, renderer, tmp_path / f"{renderer}.exr", 64, samples, 16, seed,
                                     tmp_path, case=case)

    assert_matches_cycles(render("adrrs", 512, 9), render("cycles", cycles_samples, 1))


class VirtualDisplay:
    """A virtual X server (Xvfb) for Blender with a window; `with VirtualDisplay() as display:` gives its
    DISPLAY string. Xvfb picks a free display number itself (-displayfd). With screen_dir, Xvfb keeps
    its screen as an XWD image in screen_dir/Xvfb_screen0 (`screen_file`): what is on screen, readable
    without asking the program that drew it."""

    def __init__(self, width=1600, height=1000, screen_dir=None):
        self.size = f"{width}x{height}x24"
        self.proc = None
        self.screen_dir = screen_dir
        self.screen_file = None if screen_dir is None else os.path.join(screen_dir, "Xvfb_screen0")

    def __enter__(self) -> str:
        exe = shutil.which("Xvfb")
        if not exe:
            message = "no Xvfb (Debian: apt-get install xvfb): the GUI tests need a virtual X server"
            if os.environ.get("CI"):
                pytest.fail(message + "; CI must install it")
            pytest.skip(message)
        read_end, write_end = os.pipe()
        extra = [] if self.screen_dir is None else ["-fbdir", str(self.screen_dir)]
        self.proc = subprocess.Popen([exe, "-displayfd", str(write_end), "-screen", "0", self.size, "-nolisten",
                                      "tcp", "-noreset", *extra], pass_fds=(write_end,), stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        os.close(write_end)
        with os.fdopen(read_end) as pipe:
            number = pipe.readline().strip()
        if not number:
            self.proc.kill()
            pytest.fail("Xvfb started but reported no display number")
        return f":{number}"

    def __exit__(self, *exc):
        if self.proc is not None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
