"""One frame's samples split across render-farm workers, as a TD runs it: the packaged add-on installed in
a throwaway profile of Debian's Blender 3.4, chunks rendered by `blender -b shot.blend -E ADRRS -f N`
with `scene.adrrs.sample_offset` set per chunk, merged by `build.py merge` and by the add-on's own merge
inside Blender (the Open Job Description template's Merge step, run with `openjd run`).

Classic roulette does not train, so there the merge of chunks 0-31 and 32-63 is the 64-sample render up
to float rounding: an exact check of the whole chain (offset, headers, weights). With ADRRS every chunk
trains its own cache: the merged image agrees with one render in the mean (the statistics in
core/tests/test_sample_offset.py; here a whole-image check against the pixel differences' noise).
"""
import json
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from adrrs_core.image_io import read_exr, read_exr_header
from blender_helpers import ROOT, blender_binary, run_blender_binary, run_bpy_module
from test_install import build_py, profile_env

SIZE = 48


@pytest.fixture(scope="module")
def farm(tmp_path_factory):
    """A 3.4 profile with the zip installed, a Cornell box .blend of 2 frames in ADRRS and one in classic
    roulette, and a function running `blender -b` on them as a farm worker would."""
    tmp = tmp_path_factory.mktemp("farm")
    exe = blender_binary()
    env = profile_env(tmp / "profile")
    build_py("install", "--blender", exe, env=env)
    shot = tmp / "shot"
    shot.mkdir()
    run_blender_binary("save_scene.py", "cornell_box", shot / "adrrs.blend", SIZE, SIZE, 2)

    def blender(blend, *args, python="", check=True):
        cmd = [exe, "-b", str(shot / blend), "--python-exit-code", "1", "-E", "ADRRS"]
        if python:
            cmd += ["--python-expr", "import bpy; a = bpy.context.scene.adrrs; " + python]
        proc = subprocess.run([*cmd, *args], capture_output=True, text=True, env=env, timeout=300, cwd=tmp)
        if check:
            assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        return proc

    classic = str(shot / "classic.blend")
    blender("adrrs.blend", python=f"a.rr_mode = 'CLASSIC'; bpy.ops.wm.save_as_mainfile(filepath={classic!r})")

    def chunk(blend, name, samples, offset, frame=1, extra=""):
        out = shot / f"{name}_"
        proc = blender(blend, "-o", f"{out}####", "-F", "OPEN_EXR", "-f", str(frame),
                       python=f"a.samples = {samples}; a.sample_offset = {offset}; " + extra)
        return shot / f"{name}_{frame:04d}.exr", proc

    return {"tmp": tmp, "shot": shot, "env": env, "exe": exe, "blender": blender, "chunk": chunk}


def merge(out, *parts, check=True):
    proc = subprocess.run([sys.executable, str(ROOT / "build.py"), "merge", str(out), *map(str, parts)],
                          capture_output=True, text=True, timeout=300)
    if check:
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


def test_classic_chunks_merge_into_the_longer_render(farm):
    a, _ = farm["chunk"]("classic.blend", "c0", 16, 0)  # unequal chunks: the weights must be their samples
    b, _ = farm["chunk"]("classic.blend", "c16", 48, 16)
    whole, _ = farm["chunk"]("classic.blend", "whole", 64, 0)
    header = read_exr_header(b)
    assert header["adrrs/samples"] == "48" and json.loads(header["adrrs/sample_ranges"]) == [[0, 16, 48]]
    assert header["adrrs/sample_offset"] == "16" and header["adrrs/seed"] == "0"
    assert json.loads(header["adrrs/settings"])["roulette"] == "classic"
    assert header["adrrs/scene"] == read_exr_header(a)["adrrs/scene"]

    merged = farm["shot"] / "merged.exr"
    summary = json.loads(merge(merged, a, b).stdout.strip().splitlines()[-1])
    assert summary["samples"] == 64 and summary["sample_ranges"] == [[0, 0, 16], [0, 16, 48]]
    image, reference = read_exr(merged), read_exr(whole)
    assert reference[..., :3].mean() > 0.05
    np.testing.assert_allclose(image, reference, rtol=1e-4, atol=1e-6)
    assert read_exr_header(merged)["adrrs/samples"] == "64"
    # Not merely the same image twice: the chunks differ.
    assert np.abs(read_exr(a) - read_exr(b)).max() > 0.05


def test_adrrs_chunks_agree_with_one_render_and_rerender_bit_identically(farm):
    parts = [farm["chunk"]("adrrs.blend", f"a{k}", 32, 32 * k)[0] for k in range(4)]
    whole, _ = farm["chunk"]("adrrs.blend", "awhole", 128, 0)
    merged = farm["shot"] / "amerged.exr"
    merge(merged, *parts)
    diff = read_exr(merged)[..., :3].astype(np.float64) - read_exr(whole)[..., :3]
    # Independent estimates of one image: the mean difference is within 5 of its standard errors (the
    # pixels' differences as the noise; a wrongly weighted or doubled chunk moves it by far more).
    standard_error = diff.std() / np.sqrt(diff.size)
    assert abs(diff.mean()) < 5 * standard_error, (diff.mean(), standard_error)
    again, _ = farm["chunk"]("adrrs.blend", "a2again", 32, 64)
    assert np.array_equal(read_exr(again), read_exr(parts[2]))


def test_merge_refuses_chunks_that_do_not_belong_together(farm):
    a, _ = farm["chunk"]("adrrs.blend", "r0", 16, 0)
    moved, _ = farm["chunk"]("adrrs.blend", "rmoved", 16, 16, extra="bpy.context.scene.camera.location.x += 0.01")
    proc = merge(farm["shot"] / "bad.exr", a, moved, check=False)
    assert proc.returncode == 1 and "is a render of a different scene or camera" in proc.stderr
    wider, _ = farm["chunk"]("adrrs.blend", "rwide", 16, 16, extra="a.window_width = 9")
    proc = merge(farm["shot"] / "bad.exr", a, wider, check=False)
    assert proc.returncode == 1 and "window_width differ" in proc.stderr
    proc = merge(farm["shot"] / "bad.exr", a, a, check=False)
    assert proc.returncode == 1 and "two chunks drew the same samples" in proc.stderr
    assert not (farm["shot"] / "bad.exr").exists()


def test_headless_progress_is_a_line_per_pass_with_time_remaining(farm):
    _, proc = farm["chunk"]("adrrs.blend", "progress", 1 << 20, 0, extra="a.time_limit = 2.0")
    lines = [line for line in proc.stdout.splitlines() if "ADRRS | " in line]
    rendering = [line for line in lines if re.search(r"\| Sample \d+/1048576 \| 00:0\d \| Remaining:00:0[0-2]$", line)]
    assert len(rendering) >= 3, lines
    # Not a line per 0.1 s poll when nothing changed: each rendering line reports new samples.
    samples = [int(re.search(r"Sample (\d+)/", line).group(1)) for line in rendering]
    assert samples == sorted(set(samples))
    assert "ADRRS | Done | Sample" in lines[-1]


def test_openjd_template_renders_frames_in_chunks_and_merges_them(farm):
    openjd = shutil.which("openjd", path=os.path.dirname(sys.executable))
    if not openjd:
        pytest.skip("openjd-cli is not installed in this environment (pip install openjd-cli)")
    out = farm["tmp"] / "openjd_out"
    out.mkdir()
    env = dict(farm["env"], PATH=os.path.dirname(sys.executable) + os.pathsep + farm["env"]["PATH"])
    proc = subprocess.run([openjd, "run", str(ROOT / "farm" / "adrrs_frame_chunks.yaml"), "--step", "Merge",
                           "--run-dependencies", "-p", f"BlendFile={farm['shot'] / 'classic.blend'}",
                           "-p", f"OutputDir={out}", "-p", "Frames=1-2", "-p", "Chunks=0-1",
                           "-p", "SamplesPerChunk=32", "-p", f"Blender={farm['exe']}"],
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    assert sorted(p.name for p in out.iterdir()) == ["chunk0_0001.exr", "chunk0_0002.exr", "chunk1_0001.exr",
                                                     "chunk1_0002.exr", "frame_0001.exr", "frame_0002.exr"]
    for frame in (1, 2):
        whole, _ = farm["chunk"]("classic.blend", f"ojd_whole{frame}", 64, 0, frame=frame)
        merged = out / f"frame_{frame:04d}.exr"
        assert read_exr_header(merged)["adrrs/samples"] == "64"
        np.testing.assert_allclose(read_exr(merged), read_exr(whole), rtol=1e-4, atol=1e-6)


def test_blender_5_multilayer_chunks_merge_into_the_longer_render(tmp_path):
    """Blender 5's own writer (multilayer, one part per pass) with the add-on of this repository."""
    paths = {}
    for name, samples, offset in (("a", 24, 0), ("b", 40, 24), ("whole", 64, 0)):
        paths[name] = tmp_path / f"{name}.exr"
        run_bpy_module("farm_chunk_bpy.py", paths[name], samples, offset, "CLASSIC")
    merge(tmp_path / "merged.exr", paths["a"], paths["b"])
    import OpenEXR
    merged = OpenEXR.File(str(tmp_path / "merged.exr"), separate_channels=True)
    whole = OpenEXR.File(str(paths["whole"]), separate_channels=True)
    assert [p.name() for p in merged.parts] == [p.name() for p in whole.parts]
    assert merged.parts[0].header["adrrs/samples"] == "64"
    for ours, reference in zip(merged.parts, whole.parts):
        assert sorted(ours.channels) == sorted(reference.channels) and ours.channels
        for name, channel in reference.channels.items():
            np.testing.assert_allclose(ours.channels[name].pixels, channel.pixels, rtol=1e-4, atol=1e-6)
