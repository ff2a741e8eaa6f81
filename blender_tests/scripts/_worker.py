"""A Blender (the bpy 5.0 module, or `blender -b --python` this file) that runs test scripts one after
another, so that the Cycles comparisons do not each pay Blender's start (blender_helpers.ScriptWorker).

Each request is a line of JSON on stdin: {"script": path, "args": [...]}. Before each script the worker
reads the factory settings again (what a fresh `--factory-startup` Blender starts from) and gives the
script the command line it would have had; the script's Python output (its ADRRS_RESULT line) and any
exception come back as one line of JSON on the file descriptor ADRRS_WORKER_REPLIES names. Blender's own
output (render progress, warnings) goes to this process's stdout and stderr as usual."""
import contextlib
import io
import json
import os
import runpy
import sys
import traceback

import bpy

replies = os.fdopen(int(os.environ["ADRRS_WORKER_REPLIES"]), "w")


def run(script: str, args: list) -> dict:
    captured = io.StringIO()
    error = None
    try:
        bpy.ops.wm.read_factory_settings()
        sys.argv = [script, "--", *args]
        with contextlib.redirect_stdout(captured):
            runpy.run_path(script, run_name="__main__")
    except SystemExit as exit_request:
        if exit_request.code not in (None, 0):
            error = f"the script exited with {exit_request.code!r}"
    except BaseException:  # the script's failure is the test's, reported there; the worker goes on
        error = traceback.format_exc()
    return {"stdout": captured.getvalue(), "error": error}


for line in sys.stdin:
    request = json.loads(line)
    replies.write(json.dumps(run(request["script"], [str(a) for a in request["args"]])) + "\n")
    replies.flush()
