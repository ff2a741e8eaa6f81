"""build.py says exactly what is missing instead of failing somewhere deep."""
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def build_module():
    spec = importlib.util.spec_from_file_location("adrrs_build", ROOT / "build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_compiler_that_cannot_do_cxx17_is_named(build_module, monkeypatch):
    monkeypatch.setenv("CXX", "/bin/false")
    with pytest.raises(build_module.BuildError, match="/bin/false cannot compile C\\+\\+17"):
        build_module.check_compiler()


def test_no_compiler_at_all_is_named(build_module, monkeypatch, tmp_path):
    monkeypatch.delenv("CXX", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))  # an empty PATH: no c++, g++ or clang++
    with pytest.raises(build_module.BuildError, match="no C\\+\\+ compiler found .*apt-get install g\\+\\+"):
        build_module.check_compiler()


def test_the_running_python_is_accepted(build_module):
    assert build_module.find_python311()  # the tests run on CPython 3.11


def test_source_digest_changes_with_content(build_module, tmp_path, monkeypatch):
    monkeypatch.setattr(build_module, "ROOT", tmp_path)
    f = tmp_path / "a.cpp"
    f.write_text("int x;")
    before = build_module.digest([f])
    f.write_text("int y;")
    assert build_module.digest([f]) != before


def test_unknown_sub_command_is_an_error():
    proc = subprocess.run([sys.executable, str(ROOT / "build.py"), "frobnicate"], capture_output=True, text=True)
    assert proc.returncode == 2 and "invalid choice: 'frobnicate'" in proc.stderr


def test_up_to_date_setup_is_skipped():
    # `build.py test` has just run setup, so a second setup must do nothing (and say so).
    proc = subprocess.run([sys.executable, str(ROOT / "build.py"), "setup"], capture_output=True, text=True,
                          cwd=ROOT, env=dict(os.environ), timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[build.py] setup: up to date"


def test_scenes_lists_every_scene_builder():
    """scenes/ holds scene builders only (tools live in tools/): each module but spec is in SCENES and
    builds a SceneSpec, or builds its scene inside Blender (its build_in_blender runs in the Blender tests:
    test_production_vs_cycles.py)."""
    import importlib

    import scenes
    from scenes.spec import SceneSpec
    modules = sorted(p.stem for p in (ROOT / "scenes").glob("*.py") if p.stem not in ("__init__", "spec"))
    assert modules == sorted(scenes.SCENES)
    for name in scenes.SCENES:
        module = importlib.import_module(f"scenes.{name}")
        if scenes.built_in_blender(module):
            assert not hasattr(module, "build"), name
        else:
            assert isinstance(module.build(), SceneSpec), name
