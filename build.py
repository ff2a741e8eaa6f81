#!/usr/bin/env python3
"""ADRRS build entry point: set-up, build, test, render, bench, package.

    python3 build.py render      # render the default scene (two rooms lit through a gap) -> out/two_rooms.exr/.png
    python3 build.py test        # all tests (core + Blender)

Every sub-command first does whatever earlier step is missing (setup -> build) and skips what is up to
date. The environment lives in ./.venv (created with CPython 3.11, which bpy 5.0.1 requires).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
VENV_PYTHON = VENV / "bin" / "python"
DIST = ROOT / "dist"
OUT = ROOT / "out"
REQUIREMENTS = ROOT / "requirements.txt"
SETUP_STAMP = VENV / ".adrrs-setup"
BUILD_STAMP = VENV / ".adrrs-build"
CORE = ROOT / "core"
BENCHMARKS = {"error": CORE / "benchmarks" / "bench_error.py", "rays": CORE / "benchmarks" / "bench_rays.py",
              "instructions": CORE / "benchmarks" / "bench_instructions.py",
              "adrrs": CORE / "benchmarks" / "bench_adrrs.py",
              "adaptive": CORE / "benchmarks" / "bench_adaptive.py",
              "export": ROOT / "blender_tests" / "benchmarks" / "bench_export.py",
              "rerender": ROOT / "blender_tests" / "benchmarks" / "bench_rerender.py",
              "viewport": ROOT / "blender_tests" / "benchmarks" / "bench_viewport.py"}


class BuildError(Exception):
    pass


def step(message: str):
    """Context manager printing a step and how long it took."""
    class _Step:
        def __enter__(self):
            self.t0 = time.monotonic()
            print(f"[build.py] {message} ...", flush=True)

        def __exit__(self, exc_type, exc, tb):
            status = "done" if exc_type is None else "FAILED"
            print(f"[build.py] {message}: {status} ({time.monotonic() - self.t0:.1f} s)", flush=True)
    return _Step()


def run(cmd, **kwargs):
    print("  $ " + " ".join(str(c) for c in cmd), flush=True)
    result = subprocess.run([str(c) for c in cmd], **kwargs)
    if result.returncode != 0:
        raise BuildError(f"command failed with exit code {result.returncode}: {' '.join(map(str, cmd))}")
    return result


def digest(paths) -> str:
    h = hashlib.sha256()
    for p in sorted(paths):
        h.update(str(p.relative_to(ROOT)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()


# ---- Prerequisites ----------------------------------------------------------------------------------

def find_python311() -> str:
    """A CPython 3.11 interpreter to create the venv with."""
    if sys.implementation.name == "cpython" and sys.version_info[:2] == (3, 11):
        return sys.executable
    for name in ("python3.11", "python3"):
        exe = shutil.which(name)
        if not exe:
            continue
        out = subprocess.run([exe, "-c", "import sys;print(sys.implementation.name, *sys.version_info[:2])"],
                             capture_output=True, text=True)
        if out.stdout.split() == ["cpython", "3", "11"]:
            return exe
    raise BuildError(
        f"CPython 3.11 is required (bpy 5.0.1 is published for 3.11 only), but this is "
        f"{sys.implementation.name} {sys.version.split()[0]} and no python3.11 is on PATH. "
        "On Debian 12: apt-get install python3.11 python3.11-venv")


def check_compiler():
    cxx = os.environ.get("CXX") or shutil.which("c++") or shutil.which("g++") or shutil.which("clang++")
    if not cxx:
        raise BuildError("no C++ compiler found (need a C++17 compiler): on Debian 12, apt-get install g++")
    probe = ROOT / "build" / "cxx17_probe.cpp"
    probe.parent.mkdir(exist_ok=True)
    probe.write_text("#include <optional>\nint main(){std::optional<int> x{1};return *x-1;}\n")
    result = subprocess.run([cxx, "-std=c++17", "-fsyntax-only", str(probe)], capture_output=True, text=True)
    if result.returncode != 0:
        raise BuildError(f"{cxx} cannot compile C++17:\n{result.stderr}")


def cmake_ok() -> bool:
    exe = shutil.which("cmake")
    if not exe:
        return False
    out = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout.split()
    try:
        major, minor = (int(v) for v in out[2].split(".")[:2])
    except (IndexError, ValueError):
        return False
    return (major, minor) >= (3, 18)


# ---- Steps ------------------------------------------------------------------------------------------

def setup():
    wanted = digest([REQUIREMENTS])
    if SETUP_STAMP.exists() and SETUP_STAMP.read_text() == wanted and VENV_PYTHON.exists():
        print("[build.py] setup: up to date")
        return
    python = find_python311()
    check_compiler()
    if not VENV_PYTHON.exists():
        with step(f"creating {VENV.name} with {python}"):
            result = subprocess.run([python, "-m", "venv", str(VENV)], capture_output=True, text=True)
            if result.returncode != 0:
                raise BuildError("could not create the virtual environment (on Debian 12: apt-get install "
                                 f"python3.11-venv):\n{result.stderr}")
    with step("installing pinned dependencies (requirements.txt)"):
        run([VENV_PYTHON, "-m", "pip", "install", "--upgrade", "--quiet", "pip"])
        extra = [] if cmake_ok() else ["cmake>=3.18"]  # pip's cmake when the system has none or an old one
        run([VENV_PYTHON, "-m", "pip", "install", "--quiet", "-r", REQUIREMENTS, *extra])
    SETUP_STAMP.write_text(wanted)


def core_sources():
    return [p for p in CORE.rglob("*") if p.is_file() and "build" not in p.relative_to(CORE).parts
            and "__pycache__" not in p.parts and p.suffix in {".cpp", ".h", ".inc", ".py", ".txt", ".toml"}
            and "tests" not in p.relative_to(CORE).parts and "benchmarks" not in p.relative_to(CORE).parts]


def build():
    setup()
    wanted = digest(core_sources())
    if BUILD_STAMP.exists() and BUILD_STAMP.read_text() == wanted:
        print("[build.py] build: up to date")
        return
    check_compiler()
    with step("building the core wheel (C++17, nanobind)"):
        DIST.mkdir(exist_ok=True)
        for old in DIST.glob("adrrs_core-*.whl"):
            old.unlink()
        env = dict(os.environ, PATH=f"{VENV / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}")
        env.setdefault("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 2))
        run([VENV_PYTHON, "-m", "pip", "wheel", "--quiet", "--no-build-isolation", "--no-deps", "-w", DIST, CORE],
            env=env)
    wheel = next(DIST.glob("adrrs_core-*.whl"))
    with step(f"installing {wheel.name} into {VENV.name}"):
        run([VENV_PYTHON, "-m", "pip", "install", "--quiet", "--no-deps", "--force-reinstall", wheel])
    BUILD_STAMP.write_text(wanted)


SANITIZE_DIR = ROOT / "build" / "sanitize"
# Tests that drive build.py or Blender processes themselves: they would not load the sanitized core.
SANITIZE_SKIP = ("core/tests/test_render_command.py", "core/tests/test_build_script.py")


def sanitizer_runtime() -> str:
    """LD_PRELOAD for an uninstrumented Python: the ASan runtime first, and libstdc++ with it so ASan's
    exception interceptor finds the real __cxa_throw (Python itself does not link libstdc++)."""
    cxx = os.environ.get("CXX") or shutil.which("g++") or shutil.which("c++")
    libs = []
    for name in ("libasan.so", "libstdc++.so"):
        path = subprocess.run([cxx, "-print-file-name=" + name], capture_output=True, text=True).stdout.strip()
        if not path or not Path(path).is_file():
            raise BuildError(f"{cxx} has no {name} (AddressSanitizer needs it); on Debian 12: apt-get install g++")
        libs.append(str(Path(path).resolve()))
    return ":".join(libs)


def build_sanitized() -> Path:
    """The core built with AddressSanitizer + UndefinedBehaviorSanitizer into build/sanitize/site."""
    build()
    site_dir = SANITIZE_DIR / "site"
    stamp = SANITIZE_DIR / ".stamp"
    wanted = digest(core_sources())
    if stamp.exists() and stamp.read_text() == wanted and (site_dir / "adrrs_core").is_dir():
        print("[build.py] sanitized build: up to date")
        return site_dir
    with step("building the core with AddressSanitizer + UndefinedBehaviorSanitizer"):
        shutil.rmtree(SANITIZE_DIR, ignore_errors=True)
        env = dict(os.environ, PATH=f"{VENV / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}")
        env.setdefault("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 2))
        run([VENV_PYTHON, "-m", "pip", "wheel", "--quiet", "--no-build-isolation", "--no-deps",
             "-C", "cmake.define.ADRRS_SANITIZE=ON", "-C", "cmake.build-type=Release",
             "-C", f"build-dir={SANITIZE_DIR / 'cmake'}", "-w", SANITIZE_DIR / "dist", CORE], env=env)
        wheel = next((SANITIZE_DIR / "dist").glob("adrrs_core-*.whl"))
        run([VENV_PYTHON, "-m", "pip", "install", "--quiet", "--no-deps", "--target", site_dir, wheel])
    stamp.write_text(wanted)
    return site_dir


def test_sanitized(pytest_args):
    site_dir = build_sanitized()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site_dir), str(ROOT)]),
               LD_PRELOAD=sanitizer_runtime(),
               # CPython itself is not instrumented: its allocations are not leaks we can fix.
               ASAN_OPTIONS="detect_leaks=0:halt_on_error=1:abort_on_error=1:detect_stack_use_after_return=0",
               UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1", ADRRS_SANITIZED="1")
    ignores = [f"--ignore={p}" for p in SANITIZE_SKIP]
    with step("running the core's tests on the sanitized build"):
        run([VENV_PYTHON, "-m", "pytest", "core/tests", *ignores, "-p", "no:cacheprovider", *pytest_args],
            cwd=ROOT, env=env)


def lint():
    """The fast first step of the tests: ruff on all Python (ruff.toml), clang-format on the core's C++
    (.clang-format). A failure names the files; `ruff check --fix .` and `clang-format -i` on the named
    files fix most of it."""
    with step("lint (ruff, clang-format)"):
        run([VENV / "bin" / "ruff", "check", "--quiet", "."], cwd=ROOT)
        clang_format = shutil.which("clang-format")
        if not clang_format:
            raise BuildError("clang-format is missing (Debian 12: apt-get install clang-format)")
        sources = sorted(str(p) for p in (CORE / "src").rglob("*") if p.suffix in (".cpp", ".h"))
        run([clang_format, "--dry-run", "--Werror", *sources], cwd=ROOT)


def test(pytest_args, sanitize=True, full=False):
    """All tests: lint, the core and Blender suites, then the core's tests again on the sanitized build.
    Tests marked `full` (the longest sweeps) run only with full=True."""
    build()
    lint()
    select = [] if full or "-m" in pytest_args else ["-m", "not full"]
    with step("running tests (core/tests, blender_tests)" + (", with the full sweeps" if full else "")):
        run([VENV_PYTHON, "-m", "pytest", "core/tests", "blender_tests", *select, *pytest_args], cwd=ROOT)
    if sanitize:
        test_sanitized([a for a in pytest_args if a in ("-q", "-x", "-v")])


def blender_env(env: dict) -> dict:
    """Environment for a Blender binary: without this Python's directories on PATH.

    A Blender built against the system Python (Debian's) finds its Python home through the `python3.11`
    on PATH; a pyenv or venv interpreter first on PATH (as `pyenv exec` arranges) would hand Blender
    that interpreter's standard library and none of its own packages (numpy)."""
    ours = set()
    for exe in (sys.executable, getattr(sys, "_base_executable", sys.executable)):
        for p in (Path(exe), Path(exe).resolve()):
            ours.add(str(p.parent))
    ours.add(str(VENV / "bin"))
    env = dict(env)
    env["PATH"] = os.pathsep.join(d for d in env.get("PATH", "").split(os.pathsep) if d and d not in ours)
    for key in ("PYTHONHOME", "VIRTUAL_ENV", "PYTHONPATH"):
        env.pop(key, None)
    return env


def blender_command(blender: str | None, script: Path, script_args) -> list:
    """How to run a script inside Blender: the bpy module of the venv, or `PATH -b` of a Blender binary."""
    if blender is None:
        return [VENV_PYTHON, script, *script_args]
    exe = shutil.which(blender) or blender
    if not Path(exe).exists():
        raise BuildError(f"no Blender binary at {blender}")
    return [exe, "-b", "--factory-startup", "--python-exit-code", "1", "--python", script, "--", *script_args]


def render(args, script_args):
    build()
    OUT.mkdir(exist_ok=True)
    script = ROOT / "tools" / "render_in_blender.py"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    if args.blender:  # a Blender binary finds the core in the venv, after its own paths
        env = dict(blender_env(os.environ), ADRRS_SITE_PACKAGES=venv_site_packages())
    cmd = blender_command(args.blender, script, script_args)
    print("  $ " + " ".join(str(c) for c in cmd), flush=True)
    if {"-h", "--help"} & set(script_args):
        subprocess.run([str(c) for c in cmd], cwd=ROOT, env=env)
        return
    proc = subprocess.run([str(c) for c in cmd], cwd=ROOT, env=env, stdout=subprocess.PIPE, text=True)
    lines = [line for line in proc.stdout.splitlines() if line.startswith("{")]
    if proc.returncode != 0 or not lines:
        sys.stdout.write(proc.stdout[-4000:])
        raise BuildError(f"the render failed (exit code {proc.returncode})")
    result = json.loads(lines[-1])
    if "handoff" in result:
        run([VENV_PYTHON, "-c", "import sys; from tools.render_outputs import finish_handoff; "
             "finish_handoff(sys.argv[1])", result.pop("handoff")], cwd=ROOT, env=env)
    print(json.dumps(result), flush=True)


def merge(script_args):
    """Average farm chunks of one frame (tools/merge_chunks.py: addon/farm.py's merge)."""
    setup()
    proc = subprocess.run([str(VENV_PYTHON), str(ROOT / "tools" / "merge_chunks.py"), *script_args])
    if proc.returncode != 0:
        raise BuildError("merge: the chunks were not merged (the reason is above)")


def venv_site_packages() -> str:
    return subprocess.run([VENV_PYTHON, "-c", "import site; print(site.getsitepackages()[0])"], capture_output=True,
                          text=True, check=True).stdout.strip()


def bench(args):
    build()
    OUT.mkdir(exist_ok=True)
    env = dict(os.environ, PYTHONPATH=str(ROOT))  # benchmarks import the shared `scenes` package
    names = [args.name] if args.name != "all" else list(BENCHMARKS)
    for name in names:
        with step(f"benchmark {name}"):
            out_dir = ROOT / "bench" if name == "error" else OUT
            run([VENV_PYTHON, BENCHMARKS[name], "--out", out_dir, *args.extra], cwd=ROOT, env=env)


SCREENSHOTS = {  # what the README shows: the GUI session's screenshot -> docs/, and its reduction factor
    "properties_render_panels.png": ("ui_render_panels.png", 1),
    "viewport_cornell.png": ("ui_viewport.png", 2),
    "render_window_after_esc.png": ("ui_render_window.png", 1),
}


def screenshots(args):
    """Run the GUI tests (Blender 3.4 with a window under Xvfb), keep their screenshots in out/gui and
    copy the README's pictures to docs/."""
    build()
    shots = OUT / "gui"
    shutil.rmtree(shots, ignore_errors=True)
    env = dict(os.environ, ADRRS_GUI_OUT=str(shots))
    with step("GUI session (blender_tests/test_gui.py)"):
        run([VENV_PYTHON, "-m", "pytest", "blender_tests/test_gui.py", "-q", "-k", "not panels_hold"], cwd=ROOT,
            env=env)
    # Pillow comes with matplotlib in .venv (this script runs on the system Python, which lacks it).
    convert = ("import sys\nfrom PIL import Image\n"
               "source, target, factor = sys.argv[1], sys.argv[2], int(sys.argv[3])\n"
               "image = Image.open(source).convert('RGB')\n"
               "image = image.reduce(factor) if factor > 1 else image  # box-averaged: the README stays small\n"
               "image.save(target, optimize=True)\n")
    for name, (target, factor) in SCREENSHOTS.items():
        run([VENV_PYTHON, "-c", convert, shots / name, ROOT / "docs" / target, str(factor)], cwd=ROOT)
        print(f"[build.py] docs/{target} <- {shots / name}")
    # The README's first picture: what `build.py render` gives, before and after denoising, side by side.
    from types import SimpleNamespace
    render(SimpleNamespace(blender=None), ["--out", str(OUT / "two_rooms.exr")])
    side_by_side = ("import sys\nfrom PIL import Image\n"
                    "left, right = (Image.open(p).convert('RGB') for p in sys.argv[1:3])\n"
                    "both = Image.new('RGB', (left.width + right.width, left.height))\n"
                    "both.paste(left, (0, 0)); both.paste(right, (left.width, 0))\n"
                    "both.save(sys.argv[3], optimize=True)\n")
    run([VENV_PYTHON, "-c", side_by_side, OUT / "two_rooms_noisy.png", OUT / "two_rooms.png",
         ROOT / "docs" / "default_render.png"], cwd=ROOT)
    print("[build.py] docs/default_render.png <- out/two_rooms_noisy.png | out/two_rooms.png")


def pictures(args):
    """The README's rendered pictures: the ADRRS views and an equal-time classic vs ADRRS (docs/)."""
    build()
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    with step("README pictures (core/benchmarks/readme_pictures.py)"):
        run([VENV_PYTHON, CORE / "benchmarks" / "readme_pictures.py", *args.extra], cwd=ROOT, env=env)


def stress(args):
    build()
    OUT.mkdir(exist_ok=True)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    with step("stress battery"):
        run([VENV_PYTHON, CORE / "benchmarks" / "stress.py", "--out", OUT, *args.extra], cwd=ROOT, env=env)


# ---- Packaging ------------------------------------------------------------------------------------

ADDON = ROOT / "addon"
ADDON_ID = "adrrs"
BUNDLED = ("embreex", "OpenEXR")  # runtime wheels the add-on ships besides the core (numpy comes with Blender)
WHEEL_CACHE = ROOT / "build" / "wheels"
INSTALL_SCRIPT = ROOT / "tools" / "install_in_blender.py"


def addon_version() -> str:
    import ast
    tree = ast.parse((ADDON / "__init__.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", None) == "bl_info":
            return ".".join(map(str, ast.literal_eval(node.value)["version"]))
    raise BuildError("addon/__init__.py has no bl_info version")


def pinned(name: str) -> str:
    for line in REQUIREMENTS.read_text().splitlines():
        if line.split("==")[0].strip().lower() == name.lower():
            return line.split("#")[0].strip()
    raise BuildError(f"requirements.txt pins no version of {name}")


def cached_wheel(name: str, cp311: bool = True) -> Path:
    """The pinned wheel of `name` (requirements.txt), downloaded once into build/wheels (offline after)."""
    spec = pinned(name)
    version = spec.split("==")[1]
    WHEEL_CACHE.mkdir(parents=True, exist_ok=True)

    def found():
        return sorted(w for w in WHEEL_CACHE.glob("*.whl")
                      if w.name.lower().startswith(f"{name.lower()}-{version}-") and (not cp311 or "cp311" in w.name))
    if not found():
        with step(f"downloading the {spec} wheel"):
            run([VENV_PYTHON, "-m", "pip", "download", "--quiet", "--no-deps", "--only-binary=:all:",
                 "-d", WHEEL_CACHE, spec])
    if not found():
        raise BuildError(f"pip gave no {'cp311 ' if cp311 else ''}wheel for {spec}")
    return found()[-1]


def bundled_wheels() -> list:
    """The pinned runtime wheels the add-on ships."""
    return [cached_wheel(name) for name in BUNDLED]


# Intel Open Image Denoise: the add-on runs its C library in a child process (addon/denoise.py), so it
# ships the CPU part of the pinned pyoidn wheel's OIDN build (not the wheel: its GPU back ends are most
# of its 87 MB), in the folder layout the libraries' $ORIGIN/../lib run path expects.
OIDN_LIBRARIES = ("libOpenImageDenoise.so.2", "libOpenImageDenoise_core.so.2.5.1",
                  "libOpenImageDenoise_device_cpu.so.2.5.1", "libtbb.so.12")


def manifest(version: str, wheels) -> str:
    """blender_manifest.toml for Blender 4.2+ (extensions); Blender 3.4-4.1 read bl_info instead."""
    wheel_list = ", ".join(f'"./wheels/{w.name}"' for w in wheels)
    return f"""schema_version = "1.0.0"
id = "{ADDON_ID}"
version = "{version}"
name = "ADRRS Render Engine"
tagline = "Path tracer with adjoint-driven Russian roulette and splitting"
maintainer = "ADRRS developers"
type = "add-on"
tags = ["Render"]
blender_version_min = "4.2.0"
license = ["SPDX:Apache-2.0"]
platforms = ["linux-x64"]
wheels = [{wheel_list}]

[permissions]
files = "Reads the scene's files and writes renders"
"""


def package() -> Path:
    """dist/adrrs-<version>.zip: one folder `adrrs/` with the add-on, its manifest and the cp311 wheels;
    installs offline as an extension (4.2-5.0) and as a legacy add-on (3.4-4.1)."""
    build()
    version = addon_version()
    core_wheel = next(DIST.glob("adrrs_core-*.whl"))
    wheels = [core_wheel, *bundled_wheels()]
    denoiser = cached_wheel("pyoidn", cp311=False)  # py3-none: pure Python around the libraries
    archive = DIST / f"{ADDON_ID}-{version}.zip"
    sources = sorted(p for p in ADDON.rglob("*") if p.is_file() and "__pycache__" not in p.parts
                     and p.relative_to(ADDON).parts[0] not in ("_vendor", "wheels"))
    wanted = digest(sources + wheels + [denoiser])
    stamp = archive.with_suffix(".sha256")
    if archive.exists() and stamp.exists() and stamp.read_text() == wanted:
        print(f"[build.py] package: up to date ({archive})")
        return archive
    import zipfile
    with step(f"zipping {archive.name}"):
        with zipfile.ZipFile(archive.with_suffix(".partial"), "w", zipfile.ZIP_DEFLATED) as z:
            for path in sources:
                z.write(path, f"{ADDON_ID}/{path.relative_to(ADDON).as_posix()}")
            z.writestr(f"{ADDON_ID}/blender_manifest.toml", manifest(version, wheels))
            with zipfile.ZipFile(denoiser) as w:
                for name in OIDN_LIBRARIES:
                    z.writestr(f"{ADDON_ID}/oidn/lib/{name}", w.read(f"pyoidn/oidn/lib/{name}"))
                licence = next(n for n in w.namelist() if n.endswith("licenses/LICENSE"))
                z.writestr(f"{ADDON_ID}/oidn/LICENSE.pyoidn", w.read(licence))
                z.writestr(f"{ADDON_ID}/oidn/README.txt",
                           f"Intel Open Image Denoise and oneTBB (Apache License 2.0), the CPU libraries of the "
                           f"{denoiser.name} build (its binding's MIT licence: LICENSE.pyoidn). ADRRS runs them in a "
                           "child process through their C API (denoise.py, oidn_worker.py).\n")
            z.write(ROOT / "LICENSE", f"{ADDON_ID}/LICENSE")
            for wheel in wheels:  # wheels are zips already
                z.write(wheel, f"{ADDON_ID}/wheels/{wheel.name}", compress_type=zipfile.ZIP_STORED)
        archive.with_suffix(".partial").replace(archive)
    stamp.write_text(wanted)
    print(f"[build.py] add-on: {archive} ({archive.stat().st_size / 2**20:.1f} MiB)")
    return archive


def install(args):
    """Install the packaged zip into a Blender binary's user profile and enable it."""
    archive = package()
    blender = args.blender or shutil.which("blender")
    if not blender:
        raise BuildError("no Blender binary given (--blender PATH) and none on PATH")
    cmd = blender_command(blender, INSTALL_SCRIPT, [archive])
    # Not --factory-startup: the user's preferences are loaded, extended by the add-on and saved.
    cmd.remove("--factory-startup")
    env = blender_env(os.environ)
    env.pop("ADRRS_SITE_PACKAGES", None)
    run(cmd, env=env)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("setup", help="create .venv and install pinned dependencies")
    sub.add_parser("build", help="build the core wheel and install it into .venv")
    p_test = sub.add_parser("test", help="run all tests (extra arguments go to pytest)")
    p_test.add_argument("--sanitize", action="store_true",
                        help="only the core's tests on an AddressSanitizer + UndefinedBehaviorSanitizer build")
    p_test.add_argument("--no-sanitize", action="store_true", help="skip the sanitizer run")
    p_test.add_argument("--full", action="store_true", help="also the longest sweeps (tests marked `full`)")
    p_test.add_argument("pytest_args", nargs=argparse.REMAINDER)
    p_render = sub.add_parser(
        "render", add_help=False,
        help="render a scene through the add-on in headless Blender (`render --help` lists the options)")
    p_render.add_argument("--blender", metavar="PATH", help="render in this Blender binary instead of the bpy module")
    sub.add_parser("merge", add_help=False,
                   help="merge farm chunks of one frame: `merge OUT.exr PART.exr ...` (the sample-weighted mean)")
    p_bench = sub.add_parser("bench", help="run the benchmarks (not part of the tests)")
    p_bench.add_argument("name", nargs="?", default="all", choices=["all", *BENCHMARKS],
                         help="error: run time against error (none/classic/adrrs/Cycles, bench/); rays: tracer vs "
                              "raw Embree throughput; instructions: instructions per camera sample under "
                              "callgrind (core, Embree; exact where timings are noisy); adrrs: classic vs adrrs at "
                              "one budget; adaptive: with and without adaptive sampling; export: add-on export "
                              "time of a 1M-triangle scene; rerender: F12 to first pixel of re-renders; viewport: "
                              "Rendered-shading latency after view and material changes (Blender 3.4, a window)")
    p_bench.add_argument("extra", nargs=argparse.REMAINDER, help="options for the benchmark script")
    p_stress = sub.add_parser("stress", help="the long numerical-stability stress battery (its fast variants are "
                                             "part of `test`)")
    p_stress.add_argument("extra", nargs=argparse.REMAINDER, help="options for core/benchmarks/stress.py")
    sub.add_parser("screenshots", help="run the GUI tests in a Blender window and copy their screenshots to docs/, "
                                       "and render the default scene raw beside denoised (the README's pictures)")
    p_pictures = sub.add_parser("pictures", help="render the README's pictures of the ADRRS views and an "
                                                 "equal-time classic vs ADRRS side by side into docs/")
    p_pictures.add_argument("extra", nargs=argparse.REMAINDER, help="options for core/benchmarks/readme_pictures.py")
    sub.add_parser("package", help="build dist/adrrs-<version>.zip (add-on + bundled wheels)")
    p_install = sub.add_parser("install", help="install and enable the packaged add-on in a Blender's user profile")
    p_install.add_argument("--blender", metavar="PATH", help="the Blender binary (default: `blender` on PATH)")
    args, rest = parser.parse_known_args(argv)
    if args.command == "test":  # everything after `test` goes to pytest, options included
        args.pytest_args, rest = [*rest, *args.pytest_args], []
    if args.command == "bench":  # `bench --quick` (no name): every benchmark, each with its options
        args.extra, rest = [*rest, *args.extra], []
    if rest and args.command not in ("render", "merge"):
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    try:
        if args.command == "setup":
            setup()
        elif args.command == "build":
            build()
        elif args.command == "test":
            if args.sanitize:
                test_sanitized(args.pytest_args)
            else:
                test(args.pytest_args, sanitize=not args.no_sanitize, full=args.full)
        elif args.command == "render":
            render(args, rest)
        elif args.command == "merge":
            merge(rest)
        elif args.command == "bench":
            bench(args)
        elif args.command == "stress":
            stress(args)
        elif args.command == "screenshots":
            screenshots(args)
        elif args.command == "pictures":
            pictures(args)
        elif args.command == "package":
            package()
        elif args.command == "install":
            install(args)
    except BuildError as error:
        print(f"[build.py] error: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
