"""Helpers for tests that run inside Blender: the bpy 5.0 module (this venv's Python) and a real
`blender -b` binary (Debian's Blender 3.4). Each Blender runs in a subprocess, so a native crash there is
a test failure, not a dead test run; scripts report one line 'ADRRS_RESULT <json>' on stdout."""
from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = Path(__file__).resolve().parent / "scripts"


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


def run_bpy_module(script: str, *args, timeout: float = 600, reports_errors: bool = False) -> dict:
    """Run a script with this Python, where `import bpy` is Blender 5.0 as a module."""
    proc = subprocess.run([sys.executable, str(SCRIPTS / script), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=_env())
    return _result(proc, f"bpy module script {script}")


def blender_binary() -> str:
    exe = os.environ.get("ADRRS_BLENDER") or shutil.which("blender")
    if not exe:
        message = "no `blender` binary on PATH (Debian: apt-get install blender python3-numpy)"
        if os.environ.get("CI"):
            pytest.fail(message + "; CI must install it")
        pytest.skip(message)
    return exe


def run_blender_binary(script: str, *args, timeout: float = 600, reports_errors: bool = False) -> dict:
    """Run a script inside `blender -b`; the core and embreex come from this venv's site-packages.

    reports_errors: the script provokes render errors on purpose; Blender 3.4 then exits with code 1
    after the script finished (a TD's `blender -b` run sees the failure), which is expected here."""
    exe = blender_binary()
    cmd = [exe, "-b", "--factory-startup", "--python-exit-code", "1", "--python", str(SCRIPTS / script), "--",
           *map(str, args)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                          env=_env(ADRRS_SITE_PACKAGES=site.getsitepackages()[0]))
    return _result(proc, f"`blender -b` script {script}", (0, 1) if reports_errors else (0,))
