"""The ADRRS render engine: F12 in Blender, `blender -b ... -E ADRRS`, and the viewport's Rendered shading.

render() exports the depsgraph (export.py), hands the arrays to the core (core_bridge.py) and drives the
core's background RenderSession: every 0.1 s it checks Esc (test_break), every second it shows the image
so far, and it keeps the stats line and progress bar moving. Any error reaches the artist through
self.report and ends the render cleanly; nothing here may take Blender down.

view_update() / view_draw() serve the 3D viewport's Rendered shading through viewport.py (one
ViewportRender per viewport engine, stopped when Blender frees the engine).
"""
from __future__ import annotations

import os
import time
import traceback

import bpy

from . import core_bridge, core_loader
from . import VERSION, denoise, farm, passes, reuse, viewport
from .export import ExportError, export_scene
from .properties import core_settings_values

POLL_SECONDS = 0.1
FIRST_POLL_SECONDS = 0.005  # until the first complete pass is shown
DISPLAY_SECONDS = 1.0

# The last finished render of this process (image as the core returned it, stats, settings), kept only
# when a script asks for it (keep_last_render = True: the command-line renderer tools/render_in_blender.py
# writes the EXR header from it, the tests read it); otherwise an artist's session would hold a
# full-resolution float image for nothing.
keep_last_render = False
last_render = None


class _Cancelled(Exception):
    pass


def _test_break_after() -> float:
    """Test hook: $ADRRS_TEST_BREAK_AFTER seconds after render() starts count as Esc (tests cannot press
    Esc in a background Blender). Unset in normal use."""
    try:
        return float(os.environ.get("ADRRS_TEST_BREAK_AFTER", "0"))
    except ValueError:
        return 0.0


def _clock(seconds: float) -> str:
    minutes, secs = divmod(int(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours:d}:{minutes:02d}:{secs:02d}" if hours else f"{minutes:02d}:{secs:02d}"


def status_line(stats: dict, values: dict, elapsed: float, remaining: float | None = None) -> str:
    """'Training 2/4 | Sample 48/256 | 00:12' while training, 'Sample 48/256 | 00:12' after, with
    ' | Remaining:00:40' while rendering (Cycles' word: farm managers read it from `blender -b` logs).

    With a time limit training ends at its share of the time or of the samples, whichever comes first,
    so the number of training passes is not known ahead: 'Training 6 (until 00:02)'."""
    parts = []
    if stats.get("training"):
        current = stats["passes_done"] + 1
        if values.get("time_limit", 0) > 0:
            parts.append(f"Training {current} (until {_clock(values['training_fraction'] * values['time_limit'])})")
        else:
            total = max(1, stats["adrrs"]["training_passes"])
            parts.append(f"Training {min(current, total)}/{total}")
    parts.append(f"Sample {stats['samples_per_pixel']}/{values['samples']}")
    parts.append(_clock(elapsed))
    if remaining is not None:
        parts.append(f"Remaining:{_clock(remaining)}")
    return " | ".join(parts)


def remaining_seconds(progress: float, render_seconds: float, time_limit: float) -> float | None:
    """Time left, extrapolated from the share of pixel samples done (None before the first ones);
    never beyond the time limit."""
    if progress <= 0.0:
        return None
    left = render_seconds * (1.0 - progress) / progress
    if time_limit > 0:
        left = min(left, max(0.0, time_limit - render_seconds))
    return max(0.0, left)


class ADRRSRenderEngine(bpy.types.RenderEngine):
    bl_idname = "ADRRS"
    bl_label = "ADRRS"
    bl_use_preview = False          # material previews use EEVEE
    bl_use_postprocess = True       # compositor and sequencer work on our result
    bl_use_eevee_viewport = True    # material preview in the viewport uses EEVEE
    bl_use_shading_nodes_custom = False  # artists build materials from Blender's standard shader nodes

    def __del__(self):
        # Blender frees the viewport's engine when Rendered shading is left (or the area closes): stop
        # its render and free the core scene now, not at some later garbage collection.
        render = getattr(self, "_viewport_render", None)
        if render is not None:
            render.stop()

    # ---- viewport (Rendered shading) ---------------------------------------------------------------------

    def _viewport(self) -> "viewport.ViewportRender":
        render = getattr(self, "_viewport_render", None)
        if render is None:
            render = self._viewport_render = viewport.ViewportRender()
        return render

    def view_update(self, context, depsgraph):
        try:
            self._viewport().sync(depsgraph)
        except Exception as error:  # a bug of ours: say so in the viewport, keep Blender alive
            traceback.print_exc()
            self._viewport().fail(f"internal error ({type(error).__name__}): {error}")
        viewport.ensure_timer()

    def view_draw(self, context, depsgraph):
        render = self._viewport()
        try:
            scene = depsgraph.scene
            render.set_view(viewport.view_spec(context.region, context.region_data, context.space_data, scene))
            # A new view's coarse level takes milliseconds: wait for it so this very redraw shows the new
            # view (a software-GL redraw costs a tenth of a second; waiting for the next would double it).
            render.poll(wait=viewport.FIRST_IMAGE_WAIT)
            self.update_stats("", render.status())
            if render.image is not None:
                from .viewport_draw import DisplayTexture  # the GPU module: only where there is a window
                display = getattr(self, "_display", None)
                if display is None:
                    display = self._display = DisplayTexture()
                display.update(render.image, render.image_serial)
                display.draw(self, scene, render.rect, context.region.height)
                render.drawn(render.image_serial)
        except Exception as error:
            traceback.print_exc()
            render.fail(f"internal error ({type(error).__name__}): {error}")
        viewport.ensure_timer()

    # ---- F12 and `blender -b` --------------------------------------------------------------------------

    def update_render_passes(self, scene=None, renderlayer=None):
        passes.register(self, scene, renderlayer)

    def render(self, depsgraph):
        global last_render
        last_render = None
        started = self._started = time.monotonic()
        self._status_log, self._display_updates = [], 0  # kept with the result: what the artist was shown
        try:
            result = self._render(depsgraph, started)
            if keep_last_render:
                last_render = result
        except _Cancelled:
            self._memory = None  # a cancelled or failed render leaves nothing to build on
            self.report({"INFO"}, "ADRRS: render cancelled")
        except (ExportError, core_loader.CoreUnavailable, ValueError, TypeError, RuntimeError) as error:
            self._memory = None
            self.report({"ERROR"}, f"ADRRS: {error}")
            print(f"ADRRS error: {error}")
        except Exception as error:  # a bug of ours: tell the artist, keep Blender alive
            self._memory = None
            traceback.print_exc()
            self.report({"ERROR"}, f"ADRRS internal error ({type(error).__name__}): {error}")

    # ---- steps ------------------------------------------------------------------------------------------

    def _status(self, text: str):
        # Blender shows only the info part in its header and in `blender -b` output.
        line = f"ADRRS | {text}"
        self.update_stats("", line)
        if len(self._status_log) < 10000:
            self._status_log.append(line)

    def _break_requested(self) -> bool:
        if self.test_break():
            return True
        after = _test_break_after()
        return after > 0 and time.monotonic() - self._started >= after

    def _check_cancel(self):
        if self._break_requested():
            raise _Cancelled()

    def _render(self, depsgraph, started: float):
        scene = depsgraph.scene
        props = scene.adrrs
        self._status("Loading the render core")
        core = core_loader.core()

        # Persistent Data (Render > Performance): Blender keeps this engine between renders and lists
        # what changed, so unchanged work is reused (reuse.py). Off: everything is built afresh.
        memory = getattr(self, "_memory", None) if scene.render.use_persistent_data else None
        changes = None
        if memory is not None:
            changes = reuse.changes_since_last_render(depsgraph)
            if changes.everything:
                memory = reuse.RenderMemory()
        elif scene.render.use_persistent_data:
            memory = reuse.RenderMemory()
        self._memory = None

        self._status("Exporting the scene")
        exported = export_scene(depsgraph, check_cancel=self._check_cancel, memory=memory,
                                changes=changes if memory is not None and memory.exported is not None else None)
        for warning in exported.warnings:
            self.report({"WARNING"}, f"ADRRS: {warning}")
            print(f"ADRRS warning: {warning}")

        values = core_settings_values(props, scene.render)
        values["data_passes"] = passes.core_passes(depsgraph.view_layer, props.use_denoising)
        values.update(passes.mist_settings(scene))
        skipped = []
        if not exported.has_light():
            # Nothing emits: the image is black (alpha still shows coverage), no need to trace paths.
            message = "the scene has no light (no emissive surface, black world): the image is black"
            self.report({"WARNING"}, f"ADRRS: {message}")
            print(f"ADRRS warning: {message}")
            skipped.append("no light in the scene")
            values.update(samples=1, max_depth=1, roulette="classic", time_limit=0.0)
        skipped.extend(exported.skipped)
        if exported.reused_meshes:
            skipped.append(f"export: {exported.reused_meshes} of {len(exported.meshes)} meshes unchanged since the "
                           "last render, not read again")

        signature = reuse.scene_signature(exported) if memory is not None else None
        if memory is not None and memory.core_scene is not None and signature == memory.signature:
            core_scene = memory.core_scene
            skipped.append("BVH: the scene is unchanged since the last render, reused")
        elif memory is not None and memory.core_scene is not None and reuse.same_geometry(signature, memory.signature):
            core_scene = core_bridge.replace_shading(memory.core_scene, exported)
            skipped.append("BVH: only materials, lamps or the world changed since the last render, reused")
        else:
            self._status(f"Building the BVH ({exported.triangles:,} triangles)")
            core_scene = core_bridge.build_core_scene(core, exported)
        camera = core_bridge.build_core_camera(core, exported.camera)
        settings = core_bridge.build_core_settings(core, values)
        self._check_cancel()
        prior = memory.trained if memory is not None and memory.core_scene is core_scene else None
        session = core.RenderSession(core_scene, camera, settings, prior=prior)
        setup_seconds = time.monotonic() - started

        result = self.begin_result(0, 0, exported.camera.width, exported.camera.height)
        try:
            image, image_samples, stats, cancelled = self._drive(session, result, values, started)
            noisy, denoise_warning = None, None
            if props.use_denoising and image_samples > 0:
                noisy, (image, denoise_warning) = image, self._denoised(session, image)
                self._fill(result.layers[0].passes[passes.NOISY_IMAGE], core_bridge.to_blender_pixels(noisy))
            self._show(result, image)
            layer = result.layers[0]
            pass_images = {}  # Blender pass name -> its image (H, W, channels), for scripts (last_render)
            core_images = {}  # each core pass read once (Cryptomatte's feeds three Blender passes)
            for render_pass in passes.enabled(depsgraph.view_layer):
                name = passes.pass_name(render_pass)
                if render_pass.core not in core_images:
                    core_images[render_pass.core] = session.data_pass(render_pass.core)
                pass_image = passes.blender_values(render_pass, core_images[render_pass.core], exported)
                pass_images[name] = pass_image
                self._fill(layer.passes[name], passes.to_blender_pixels(pass_image))
            # Into every EXR header Blender writes of this frame: what `build.py merge` weights chunks of a
            # farm render by and checks they belong together (farm.py), and where Cryptomatte readers find
            # their layers. The frame's result, not the tile's.
            header = {**farm.header_fields(values, image_samples, farm.scene_digest(exported), VERSION),
                      **passes.metadata(depsgraph.view_layer, exported)}
            for key, value in header.items():
                self.get_result().stamp_data_add_field(key, value)
        finally:
            self.end_result(result)
        stats["export"] = {"seconds": exported.seconds, "meshes": len(exported.meshes),
                           "instances": len(exported.instances), "triangles": exported.triangles,
                           "materials": len(exported.materials), "lamps": len(exported.lamps)}
        stats["warnings"] = list(exported.warnings) + ([denoise_warning] if denoise_warning else [])
        stats["setup_seconds"] = setup_seconds
        stats["first_pixel_seconds"] = self._first_pixel_seconds
        stats["skipped"] = [*skipped, *stats.get("skipped", [])]
        if memory is not None and not cancelled:
            memory.exported, memory.signature, memory.core_scene = exported, signature, core_scene
            memory.trained = session.trained()
            self._memory = memory
        # What was skipped shows in the final stats line, briefly (the full reasons are in the statistics).
        short = ", ".join(reason.split(":")[0] for reason in stats.get("skipped", []))
        self._status(("Cancelled | " if cancelled else "Done | ") + (f"Skipped {short} | " if short else "") +
                     status_line(stats, values, time.monotonic() - started))
        return {"image": image, "stats": stats, "settings": values, "border": exported.camera.border,
                "header": header,  # the farm fields (farm.py) Blender writes into the frame's EXR header
                "passes": pass_images, "noisy_image": noisy,
                # time.monotonic() when Esc was seen and when the render handed its image back
                "break_seen_at": getattr(self, "_break_seen", None), "finished_at": time.monotonic(),
                "cancelled": cancelled, "status_log": self._status_log, "display_updates": self._display_updates}

    def _drive(self, session, result, values, started):
        """Run the session to its end (or Esc); returns (image, its samples per pixel, stats, cancelled)."""
        session.start()
        self._first_pixel_seconds = None
        # `blender -b` prints every stats update as a log line: there a line per pass (samples done, time
        # remaining) is what a farm manager's log wants, not ten a second.
        logged_pass = None
        time_limit = values["time_limit"]
        last_display = time.monotonic()
        complete_spp, complete_image = 0, None
        cancelled = False
        # Until the first complete pass is on screen, poll often and show it at once: that is the artist's
        # "first pixel" (a re-render that reuses everything gets there in a few milliseconds).
        while not session.wait(POLL_SECONDS if complete_image is not None else FIRST_POLL_SECONDS):
            if self._break_requested():
                self._break_seen = time.monotonic()
                session.cancel()
                cancelled = True
                session.wait()
                break
            stats = session.stats()
            if stats["samples_per_pixel"] > complete_spp:
                # Every pixel now has this many samples: what Esc leaves on screen.
                complete_spp, complete_image = stats["samples_per_pixel"], session.image()

            now = time.monotonic()
            progress = session.progress
            if time_limit > 0:
                progress = max(progress, min(1.0, stats["seconds"] / time_limit))
            self.update_progress(progress)
            this_pass = (stats["passes_done"], stats["samples_per_pixel"], stats.get("training"))
            if not bpy.app.background or this_pass != logged_pass:
                logged_pass = this_pass
                remaining = remaining_seconds(session.progress, stats["seconds"], time_limit)
                self._status(status_line(stats, values, now - started, remaining))
            first = complete_image is not None and self._display_updates == 0
            if complete_image is not None and (first or now - last_display >= DISPLAY_SECONDS):
                self._show(result, complete_image)
                self.update_result(result)
                self._display_updates += 1
                last_display = now
                if self._first_pixel_seconds is None:
                    self._first_pixel_seconds = time.monotonic() - started
        if self._first_pixel_seconds is None:
            self._first_pixel_seconds = time.monotonic() - started
        stats = session.stats()
        if cancelled and complete_image is not None and stats["samples_per_pixel"] <= complete_spp:
            image, image_samples = complete_image, complete_spp
        else:
            image, image_samples = session.image(), stats["samples_per_pixel"]
        self.update_progress(1.0)
        return image, image_samples, stats, cancelled

    def _denoised(self, session, image):
        """(the image denoised, alpha kept; None), or (the image itself, the warning) when the denoiser
        cannot run."""
        self._status("Denoising")
        try:
            rgb = denoise.denoise(image, session.data_pass("denoising_albedo"), session.data_pass("denoising_normal"))
        except denoise.DenoiseUnavailable as error:
            self.report({"WARNING"}, f"ADRRS: {error}")
            print(f"ADRRS warning: {error}")
            return image, str(error)
        out = image.copy()
        out[..., :3] = rgb
        return out, None

    @classmethod
    def _show(cls, result, image):
        cls._fill(result.layers[0].passes["Combined"], core_bridge.to_blender_pixels(image))

    @staticmethod
    def _fill(render_pass, pixels):
        """Set a pass of a render result from (W*H, channels) pixels, rows bottom to top."""
        rect = render_pass.rect
        if len(rect) != len(pixels):
            raise RuntimeError(f"render pass {render_pass.name} has {len(rect)} pixels, the core gave {len(pixels)}")
        try:
            rect.foreach_set(pixels.ravel())  # Blender 4.x and later take a flat float buffer
        except TypeError:
            rect.foreach_set(pixels)          # Blender 3.x wants one row per pixel


# Panels of the built-in engines that work for any engine besides those tagged BLENDER_RENDER (camera,
# light, output, colour management, ...): material slots and node-based surfaces, the world's surface.
EXTRA_PANELS = ("EEVEE_MATERIAL_PT_context_material", "EEVEE_MATERIAL_PT_surface", "EEVEE_WORLD_PT_surface")
# BLENDER_RENDER panels that describe EEVEE/Workbench-only settings.
EXCLUDED_PANELS = ("VIEWLAYER_PT_filter", "VIEWLAYER_PT_layer_passes")


def compatible_panels():
    """Blender's own panels that stay usable while ADRRS is the engine."""
    panels = [p for p in bpy.types.Panel.__subclasses__()
              if "BLENDER_RENDER" in getattr(p, "COMPAT_ENGINES", ()) and p.__name__ not in EXCLUDED_PANELS]
    panels += [getattr(bpy.types, name) for name in EXTRA_PANELS if hasattr(bpy.types, name)]
    return [p for p in dict.fromkeys(panels) if isinstance(getattr(p, "COMPAT_ENGINES", None), set)]


def register():
    bpy.utils.register_class(ADRRSRenderEngine)
    for panel in compatible_panels():
        panel.COMPAT_ENGINES.add(ADRRSRenderEngine.bl_idname)
    viewport.register()


def unregister():
    viewport.unregister()
    for panel in compatible_panels():
        panel.COMPAT_ENGINES.discard(ADRRSRenderEngine.bl_idname)
    bpy.utils.unregister_class(ADRRSRenderEngine)
