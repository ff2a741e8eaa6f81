# Open Job Description job template (the open format AWS Deadline Cloud runs; `openjd run` runs it on one
# machine): frames x sample chunks of one .blend rendered by ADRRS, then each frame's chunks merged.
#
# Every Render task renders one frame with SamplesPerChunk samples from sample offset Chunk x
# SamplesPerChunk, so the chunks of a frame draw disjoint random numbers (and each trains its own ADRRS
# cache); the Merge task of a frame, once all its chunks are done, writes their sample-weighted mean with
# the add-on's own merge (farm.py), run inside Blender. Needs on every worker: Blender with the ADRRS
# add-on installed and enabled in the profile the job runs with (`python3 build.py install --blender PATH`).
#
#   openjd run farm/adrrs_frame_chunks.yaml --step Merge --run-dependencies \
#       -p BlendFile=/shots/shot.blend -p OutputDir=/shots/out -p Frames=1-2 -p Chunks=0-3 -p SamplesPerChunk=64
#
# Output: OutputDir/chunk<C>_<FFFF>.exr per task, OutputDir/frame_<FFFF>.exr per frame (the merged image;
# its header says the total samples and which sample ranges went in).
specificationVersion: 'jobtemplate-2023-09'
name: ADRRS frames {{Param.Frames}} in sample chunks {{Param.Chunks}}
parameterDefinitions:
- name: BlendFile
  type: PATH
  objectType: FILE
  dataFlow: IN
  description: The .blend to render (its ADRRS settings apply; samples and sample offset are set per chunk).
- name: OutputDir
  type: PATH
  objectType: DIRECTORY
  dataFlow: OUT
  description: Where the chunks and the merged frames are written.
- name: Frames
  type: STRING
  default: "1"
  description: Frames to render, as an Open Job Description range ("1-10", "1,5,9", "1-9:2").
- name: Chunks
  type: STRING
  default: "0-3"
  description: Chunk indices per frame ("0-3" is four chunks); chunk C draws samples from C x SamplesPerChunk on.
- name: SamplesPerChunk
  type: INT
  default: 64
  minValue: 1
  description: Samples per pixel of each chunk (a frame gets SamplesPerChunk x number of chunks).
- name: Blender
  type: STRING
  default: blender
  description: The Blender binary on the workers.
steps:
- name: Render
  parameterSpace:
    taskParameterDefinitions:
    - name: Frame
      type: INT
      range: "{{Param.Frames}}"
    - name: Chunk
      type: INT
      range: "{{Param.Chunks}}"
  script:
    actions:
      onRun:
        command: "{{Param.Blender}}"
        args:
        - "-b"
        - "{{Param.BlendFile}}"
        - "--python-exit-code"
        - "1"
        - "-E"
        - "ADRRS"
        - "-o"
        - "{{Param.OutputDir}}/chunk{{Task.Param.Chunk}}_####"
        - "-F"
        - "OPEN_EXR"
        - "--python-expr"
        - "import bpy; a = bpy.context.scene.adrrs; a.samples = {{Param.SamplesPerChunk}}; a.sample_offset = {{Task.Param.Chunk}} * {{Param.SamplesPerChunk}}"
        - "-f"
        - "{{Task.Param.Frame}}"
- name: Merge
  dependencies:
  - dependsOn: Render
  parameterSpace:
    taskParameterDefinitions:
    - name: Frame
      type: INT
      range: "{{Param.Frames}}"
  script:
    embeddedFiles:
    - name: MergeScript
      type: TEXT
      filename: merge_frame.py
      data: |
        # Inside Blender: the installed ADRRS add-on's farm.merge over this frame's chunk files.
        import glob
        import importlib
        import json
        import os
        import sys

        import bpy

        out_dir, frame = sys.argv[sys.argv.index("--") + 1:][:2]
        frame = int(frame)
        names = [n for n in bpy.context.preferences.addons.keys() if n == "adrrs" or n.endswith(".adrrs")]
        if not names:
            sys.exit("ADRRS merge: the ADRRS add-on is not enabled in this Blender profile")
        farm = importlib.import_module(names[0] + ".farm")
        parts = sorted(glob.glob(os.path.join(out_dir, f"chunk*_{frame:04d}.exr")))
        try:
            summary = farm.merge(os.path.join(out_dir, f"frame_{frame:04d}.exr"), parts)
        except farm.MergeError as error:
            sys.exit(f"ADRRS {error}")
        print("ADRRS merged " + json.dumps(summary), flush=True)
    actions:
      onRun:
        command: "{{Param.Blender}}"
        args:
        - "-b"
        - "--python-exit-code"
        - "1"
        - "--python"
        - "{{Task.File.MergeScript}}"
        - "--"
        - "{{Param.OutputDir}}"
        - "{{Task.Param.Frame}}"
