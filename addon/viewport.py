"""Rendered shading in the 3D viewport: what the artist looks through, rendered progressively.

The engine's ``view_update`` / ``view_draw`` (engine.py) hand each viewport's depsgraph and view to one
``ViewportRender``; drawing its image with Blender's GPU module is viewport_draw.py. Here:

- **The view as a core camera** (``view_camera``): the region's view matrix and projection (window)
  matrix are all Blender uses to draw the viewport, for a free perspective or orthographic view and
  for the view through the scene camera alike (there the projection already holds the camera's lens,
  sensor fit, shift and the viewport's zoom and offset). So one mapping serves every view, and looking
  through the camera with a region of the render's aspect gives exactly F12's rays.
- **A first image at once**: a change starts coarse levels (about 128 x 128 pixels, then twice as
  fine, one sample each, classic roulette) before the full-resolution render, as Cycles' viewport does.
- **Refining**: the full-resolution render adds one sample per pixel at a time (``max_pass_samples``
  1) up to ``viewport_samples`` (0: until stopped); the image is re-read at most every REFRESH_SECONDS.
- **ADRRS restarts with the image**: training (its share of the F12 samples, the budget the artist
  tuned) begins again whenever the view or the scene changes. Its first pass is classic roulette and
  unreliable cache entries fall back to it, the same expected image; the status line says which.
- **Reuse**: a view change re-exports nothing and keeps the core scene and its BVH; a depsgraph update
  re-reads only objects whose geometry changed (reuse.py's memory, as for re-renders), keeps the core
  scene when the exported scene is the same, and swaps only materials, lamps and world when meshes and
  placements are unchanged (the BVH stays). ``update_log`` records what each update did.
- **Nothing left running**: ``stop()`` cancels the render and drops the core scene; the engine calls it
  when Blender frees the viewport engine, and ``poll_all`` also stops every viewport render once no
  3D view shows Rendered shading (the safety net for a file closed or the add-on disabled).
"""
from __future__ import annotations

import math
import time
import weakref
from dataclasses import dataclass

import numpy as np

from . import core_bridge, core_loader, reuse
from .export import (ExportedCamera, ExportedLens, ExportError, export_lens, export_panorama, export_scene,
                     render_size)
from .properties import LEARNED_RR_MODES, core_settings_values

FIRST_LEVEL_PIXELS = 16384   # the coarse first image: about 128 x 128 pixels, milliseconds to render
UNLIMITED_SAMPLES = 1 << 24  # viewport_samples = 0 (the core's largest sample count)
REFRESH_SECONDS = 0.25       # the refining image is re-read at most this often
POLL_FAST, POLL_SLOW = 0.01, 0.1  # timer interval while a new image is due / while refining
FIRST_IMAGE_WAIT = 0.03      # view_draw waits this long for a new view's coarse level


@dataclass(frozen=True)
class ViewSpec:
    """What one 3D viewport region shows, as plain comparable values: any change restarts the image."""
    view_matrix: tuple      # world -> view, 4 x 4 rows
    window_matrix: tuple    # view -> clip space (OpenGL conventions), 4 x 4 rows
    width: int              # region size in pixels
    height: int
    perspective: bool
    border: tuple = (0, 0, 0, 0)  # region pixels (x0, y0, x1, y1), y down, exclusive; zeros: whole region
    lens: ExportedLens | None = None  # looking through the scene camera: its depth of field (as Cycles)
    # Looking through a panoramic camera: its fields (export_panorama's, as sorted items), the camera
    # frame in region pixels (x0, y0, x1, y1), y up, which Cycles maps the panorama onto, and the camera's
    # (shift_x, shift_y, clip_start, clip_end).
    panorama: tuple = ()
    frame: tuple = ()
    panorama_view: tuple = ()


def _rows(matrix) -> tuple:
    return tuple(tuple(float(matrix[r][c]) for c in range(4)) for r in range(4))


def view_camera(view: ViewSpec, divisor: int = 1) -> ExportedCamera:
    """The core camera that traces the rays Blender's viewport draws, at 1/divisor of the resolution.

    From the projection P (rows; horizontal sensor fit, so the field of view spans the width):
    perspective: x_ndc = (P00 x + P02 z) / -z, so at unit depth the view spans 2/P00 and is centred at
    P02/P00 (shift P02/2 in units of the span), likewise P12/P11 vertically; near and far planes are
    P23/(P22 -+ 1). Orthographic: span 2/P00, centre -P03/P00, near (P23+1)/P22, far (P23-1)/P22; a near
    plane behind the view origin (Blender's ortho views clip from -far) moves the origin back instead,
    since the core clips from 0."""
    p = view.window_matrix
    to_world = np.linalg.inv(np.array(view.view_matrix, dtype=np.float64))
    for axis in range(3):
        to_world[:3, axis] /= np.linalg.norm(to_world[:3, axis])
    width = max(1, -(-view.width // divisor))
    height = max(1, -(-view.height // divisor))
    if view.perspective:
        fov = 2.0 * math.atan(1.0 / p[0][0])
        shift_x, shift_y = p[0][2] / 2.0, p[1][2] * p[0][0] / (2.0 * p[1][1])
        near, far = p[2][3] / (p[2][2] - 1.0), p[2][3] / (p[2][2] + 1.0)
        ortho_scale = 1.0
    else:
        fov = 0.8575
        ortho_scale = 2.0 / p[0][0]
        shift_x, shift_y = -p[0][3] / 2.0, -p[1][3] * p[0][0] / (2.0 * p[1][1])
        near, far = (p[2][3] + 1.0) / p[2][2], (p[2][3] - 1.0) / p[2][2]
        if near < 0.0:
            to_world[:3, 3] += to_world[:3, 2] * -near  # back along +Z (the view looks down -Z)
            near, far = 0.0, far - near
    border = (0, 0, 0, 0)
    if any(view.border):
        x0, y0, x1, y1 = view.border
        border = (x0 // divisor, y0 // divisor, min(width, -(-x1 // divisor)), min(height, -(-y1 // divisor)))
        if border == (0, 0, width, height):
            border = (0, 0, 0, 0)
    if view.panorama:  # the camera's panorama on its frame, as Cycles draws it there (its clipping too)
        return ExportedCamera(matrix=to_world, projection="panoramic", fov=float(fov), ortho_scale=1.0,
                              sensor_fit="horizontal", shift_x=view.panorama_view[0],
                              shift_y=view.panorama_view[1], clip_start=view.panorama_view[2],
                              clip_end=view.panorama_view[3], width=width, height=height,
                              border=border, lens=view.lens,
                              panorama=dict(view.panorama, panorama_frame=panorama_frame(view)))
    return ExportedCamera(matrix=to_world, projection="perspective" if view.perspective else "orthographic",
                          fov=float(fov), ortho_scale=float(ortho_scale), sensor_fit="horizontal",
                          shift_x=float(shift_x), shift_y=float(shift_y), clip_start=float(max(near, 0.0)),
                          clip_end=float(far), width=width, height=height, border=border, lens=view.lens)


def panorama_frame(view: ViewSpec) -> tuple:
    """The region's left, bottom, right and top edges in the camera frame's unit square."""
    x0, y0, x1, y1 = view.frame
    fw, fh = max(x1 - x0, 1e-6), max(y1 - y0, 1e-6)
    return (-x0 / fw, -y0 / fh, (view.width - x0) / fw, (view.height - y0) / fh)


def view_spec(region, region_3d, space, scene) -> ViewSpec:
    """The ViewSpec of a 3D viewport region (context.region, context.region_data, context.space_data).

    Render border: looking through the camera, the scene's (Output > Render Region) inside the camera
    frame; otherwise the viewport's own (View > Render Region), as Cycles does."""
    width, height = int(region.width), int(region.height)
    border = (0, 0, 0, 0)
    lens = None
    panorama, frame, panorama_view = (), (), ()
    if region_3d.view_perspective == "CAMERA" and scene.camera is not None:
        panoramic = scene.camera.type == "CAMERA" and scene.camera.data.type == "PANO"
        if panoramic or scene.render.use_border:
            frame = camera_frame(region, region_3d, scene)
        if scene.camera.type == "CAMERA":
            lens = export_lens(scene.camera)
        if panoramic:
            panorama = tuple(sorted(export_panorama(scene.camera, *render_size(scene.render), scene.render).items()))
            cam = scene.camera.data
            panorama_view = (float(cam.shift_x), float(cam.shift_y), float(cam.clip_start), float(cam.clip_end))
        if scene.render.use_border:
            x0, y0, x1, y1 = frame
            r = scene.render
            border = _pixel_rect(x0 + (x1 - x0) * r.border_min_x, y0 + (y1 - y0) * r.border_min_y,
                                 x0 + (x1 - x0) * r.border_max_x, y0 + (y1 - y0) * r.border_max_y, width, height)
    elif getattr(space, "use_render_border", False):
        border = _pixel_rect(width * space.render_border_min_x, height * space.render_border_min_y,
                             width * space.render_border_max_x, height * space.render_border_max_y, width, height)
    return ViewSpec(_rows(region_3d.view_matrix), _rows(region_3d.window_matrix), width, height,
                    bool(region_3d.is_perspective), border, lens, panorama, frame if panorama else (), panorama_view)


def camera_frame(region, region_3d, scene) -> tuple:
    """The scene camera's frame in region pixels (x0, y0, x1, y1), y up, as the viewport draws it."""
    from bpy_extras.view3d_utils import location_3d_to_region_2d
    camera = scene.camera
    corners = [camera.matrix_world @ v for v in camera.data.view_frame(scene=scene)]
    points = [location_3d_to_region_2d(region, region_3d, c) for c in corners]
    points = [p for p in points if p is not None]
    if not points:
        return (0.0, 0.0, float(region.width), float(region.height))
    xs, ys = [p.x for p in points], [p.y for p in points]
    return (min(xs), min(ys), max(xs), max(ys))


def _pixel_rect(x0, y0_up, x1, y1_up, width, height) -> tuple:
    """A y-up float rectangle as whole region pixels, y down, clipped; zeros when it covers the region."""
    ix0, ix1 = max(0, int(math.floor(x0))), min(width, int(math.ceil(x1)))
    iy0, iy1 = max(0, int(math.floor(height - y1_up))), min(height, int(math.ceil(height - y0_up)))
    if ix1 <= ix0 or iy1 <= iy0:
        ix0, iy0, ix1, iy1 = 0, 0, 1, 1  # an empty border renders one pixel, not the whole view
    rect = (ix0, iy0, ix1, iy1)
    return (0, 0, 0, 0) if rect == (0, 0, width, height) else rect


def viewport_settings_values(props, render) -> dict:
    """The core settings for the viewport: F12's, with the viewport's sample count, no time limit, one
    sample per pass, and ADRRS training of the F12 training samples (the budget the artist tuned)."""
    values = core_settings_values(props, render)
    samples = int(props.viewport_samples) or UNLIMITED_SAMPLES
    training = min(samples, max(1, round(values["training_fraction"] * values["samples"])))
    values.update(samples=samples, time_limit=0.0, max_pass_samples=1,
                  # training_samples() rounds fraction * samples: training / samples gives exactly `training`
                  # (both below 2^24, so the float32 quotient times samples rounds back to it)
                  training_fraction=training / samples)
    return values


def preview_values(values: dict) -> dict:
    """A coarse level: one sample, classic roulette (training on it would be thrown away)."""
    return dict(values, samples=1, roulette="classic" if values["roulette"] != "none" else "none",
                training_fraction=1.0)


def levels(view: ViewSpec) -> list:
    """Resolution divisors to render, coarse to fine, ending with 1: the first has at most
    FIRST_LEVEL_PIXELS pixels, each next one twice the resolution."""
    divisor = 1
    while view.width * view.height > FIRST_LEVEL_PIXELS * divisor * divisor:
        divisor *= 2
    return [divisor >> k for k in range(divisor.bit_length())]


_live = weakref.WeakSet()


class ViewportRender:
    """One viewport's Rendered shading: the exported scene, the core scene, the render of the current view."""

    def __init__(self):
        self.memory = reuse.RenderMemory()
        self.exported = None       # the last ExportedScene
        self.signature = None
        self.core_scene = None
        self.values = None         # core settings values of the full-resolution render
        self.view = None
        self.session = None
        self.divisor = 1           # resolution divisor of the running session
        self.pending = []          # divisors still to render after it
        self.restarted_at = 0.0
        self.restarts = 0
        self.image = None          # newest image to draw: pixels (H, W, 4) top row first
        self.rect = None           # where it goes: region pixels (x0, y0, x1, y1), y down
        self.image_serial = 0      # bumped with every new image
        self.done = False          # the full-resolution render finished and its last image was taken
        self.first_image_seconds = None  # restart -> first image of the current view taken from the core
        self.first_draw_seconds = None   # restart -> that image drawn
        self.first_drawn_at = None       # when (time.monotonic()), for timing from outside
        self.first_serial = None
        self.last_read = 0.0
        self.last_progress = -1.0
        self.error = None
        self.warnings = []
        self.update_log = []       # one dict per sync: what was read again and what was kept
        _live.add(self)

    # ---- scene ------------------------------------------------------------------------------------------

    def sync(self, depsgraph):
        """view_update: export what changed; restart the image when the scene or the settings changed."""
        t0 = time.perf_counter()
        try:
            core = core_loader.core()
            first = self.exported is None
            changes = None if first else reuse.changes_since_last_render(depsgraph)
            if changes is not None and changes.everything:
                self.memory, changes = reuse.RenderMemory(), None
            exported = export_scene(depsgraph, memory=self.memory, changes=changes, with_camera=False)
            scene = depsgraph.scene  # the original: its settings as the artist set them (F12 reads them so too)
            values = viewport_settings_values(scene.adrrs, scene.render)
            if not exported.has_light():
                values.update(samples=1, max_depth=1, roulette="classic", training_fraction=1.0)
            signature = reuse.scene_signature(exported)
            exported_seconds = time.perf_counter() - t0
            if first or self.core_scene is None:
                self.core_scene, scene_state = core_bridge.build_core_scene(core, exported), "built"
            elif signature == self.signature:
                scene_state = "kept"
            elif reuse.same_geometry(signature, self.signature):
                core_bridge.replace_shading(self.core_scene, exported)  # the BVH stays
                scene_state = "shading replaced"
            else:
                self.core_scene, scene_state = core_bridge.build_core_scene(core, exported), "rebuilt"
        except (ExportError, core_loader.CoreUnavailable, ValueError, TypeError, RuntimeError) as error:
            self.fail(str(error))
            return
        self.warnings = list(exported.warnings)
        restart = scene_state != "kept" or values != self.values
        self.update_log.append({"meshes_read": len(exported.meshes) - exported.reused_meshes,
                                "meshes_reused": exported.reused_meshes, "core_scene": scene_state,
                                "settings_changed": values != self.values, "restarted": restart,
                                "export_seconds": exported_seconds, "seconds": time.perf_counter() - t0})
        del self.update_log[:-100]
        self.exported, self.signature, self.values = exported, signature, values
        self.error = None
        if restart and self.view is not None:
            self.restart()

    def set_view(self, view: ViewSpec):
        """view_draw: a different view (orbit, zoom, region size, camera) restarts the image, nothing else."""
        if view != self.view:
            self.view = view
            if self.core_scene is not None:
                self.restart()

    # ---- rendering --------------------------------------------------------------------------------------

    def restart(self):
        self._drop_session()
        self.restarts += 1
        self.restarted_at = time.monotonic()
        self.first_image_seconds = self.first_draw_seconds = self.first_drawn_at = None
        divisors = levels(self.view)
        self.pending = divisors[1:]
        self.done = False
        self._start(divisors[0])

    def _start(self, divisor: int):
        core = core_loader.core()
        values = self.values if divisor == 1 else preview_values(self.values)
        try:
            camera = core_bridge.build_core_camera(core, view_camera(self.view, divisor))
            session = core.RenderSession(self.core_scene, camera, core_bridge.build_core_settings(core, values))
            session.start()
        except (ValueError, TypeError, RuntimeError) as error:
            self.fail(str(error))
            return
        self.session, self.divisor = session, divisor
        self.last_progress = -1.0

    def poll(self, wait: float = 0.0) -> bool:
        """Take a new image from the core when there is one (and start the next level); True if taken.
        wait: seconds to wait for the first image of a new view (GIL released), none once there is one."""
        session = self.session
        if session is None:
            return False
        try:
            if wait > 0.0 and self.first_image_seconds is None and self.divisor > 1:
                session.wait(wait)
            finished = session.finished
            if finished:
                session.wait(0.0)  # rethrows a render error
            if self.divisor > 1:
                if not finished:
                    return False
                self._take(session)
                if self.pending:
                    self._start(self.pending.pop(0))
                return True
            now = time.monotonic()
            if not finished:
                if session.stats()["passes_done"] == 0:
                    return False  # keep showing the coarse level until every pixel has a sample
                if now - self.last_read < REFRESH_SECONDS:
                    return False
            progress = session.progress
            if progress == self.last_progress and not finished:
                return False
            self.last_progress = progress
            self._take(session)
            self.done = finished
            return True
        except RuntimeError as error:
            self.fail(str(error))
            return False

    def _take(self, session):
        self.image = session.image()
        x0, y0, x1, y1 = view_camera(self.view, self.divisor).border
        d = self.divisor
        if (x0, y0, x1, y1) == (0, 0, 0, 0):
            self.rect = (0, 0, self.image.shape[1] * d, self.image.shape[0] * d)
        else:
            self.rect = (x0 * d, y0 * d, x1 * d, y1 * d)
        self.image_serial += 1
        self.last_read = time.monotonic()
        if self.first_image_seconds is None:
            self.first_image_seconds = self.last_read - self.restarted_at
            self.first_serial = self.image_serial

    def drawn(self, serial: int):
        """view_draw drew image `serial`: the first drawn image of a view times the artist's wait."""
        if self.first_draw_seconds is None and serial == self.first_serial:
            self.first_draw_seconds = time.monotonic() - self.restarted_at
            self.first_drawn_at = time.monotonic()

    def busy(self) -> bool:
        """A render is running or its last image is still to be taken (the timer keeps polling)."""
        return self.session is not None and not self.done

    def status(self) -> str:
        if self.error:
            return f"ADRRS | Error: {self.error}"
        session = self.session
        if session is None:
            return "ADRRS | Waiting for the scene"
        if self.divisor > 1:
            return f"ADRRS | Preview at 1/{self.divisor} resolution"
        stats = session.stats()
        values = self.values
        target = "unlimited" if values["samples"] >= UNLIMITED_SAMPLES else str(values["samples"])
        parts = [f"Sample {stats['samples_per_pixel']}/{target}"]
        if stats["passes_done"] == 0 and not stats["training"]:
            pass  # starting: the roulette the render uses shows once it knows
        elif stats["training"]:
            total = max(1, stats["adrrs"]["training_passes"])
            parts.insert(0, f"Training {min(stats['passes_done'] + 1, total)}/{total} (classic roulette "
                            "where the cache is not yet reliable)")
        elif values["roulette"].upper() in LEARNED_RR_MODES:
            name = values["roulette"].upper()
            decided = stats["adrrs"]["training_samples"] and (values["roulette"] == "adrrs" or
                                                               stats["adrrs"]["ears_image_factor"] > 0)
            parts.insert(0, f"{name} roulette and splitting" if decided else
                         f"Classic roulette (nothing for {name} to decide)")
        if session.finished:
            parts.insert(0, "Done")
        minutes, seconds = divmod(int(time.monotonic() - self.restarted_at), 60)
        parts.append(f"{minutes:02d}:{seconds:02d}")
        return "ADRRS | " + " | ".join(parts)

    def fail(self, message: str):
        self.error = message
        self._drop_session()
        print(f"ADRRS viewport error: {message}")

    def _drop_session(self):
        session, self.session = self.session, None
        self.pending = []
        if session is not None:
            session.cancel()  # returns at once; dropping the last reference joins its threads

    def stop(self):
        """Cancel the render and free the core scene (the viewport left Rendered shading)."""
        self._drop_session()
        self.core_scene = self.exported = self.signature = self.values = None
        self.memory = reuse.RenderMemory()
        self.image = None


def live() -> list:
    return list(_live)


def stop_all():
    for render in live():
        render.stop()


# ---- the timer that keeps viewports refining ---------------------------------------------------------

def rendered_views():
    """The 3D view areas of all windows that show ADRRS's Rendered shading."""
    import bpy
    areas = []
    for window in bpy.context.window_manager.windows:
        if window.scene.render.engine != "ADRRS":
            continue
        for area in window.screen.areas:
            if area.type == "VIEW_3D" and area.spaces.active.shading.type == "RENDERED":
                areas.append(area)
    return areas


def _tick():
    """Poll every viewport render; redraw the rendered views when one has a new image. Ends itself when
    nothing renders, and stops every render once no view shows Rendered shading."""
    renders = live()
    if not renders:
        return None
    views = rendered_views()
    if not views:
        stop_all()
        return None
    fresh = False
    for render in renders:
        fresh = render.poll() or fresh
    if fresh:
        for area in views:
            area.tag_redraw()
    waiting = [r for r in renders if r.busy()]
    if not waiting:
        return None
    return POLL_FAST if any(r.first_image_seconds is None or r.divisor > 1 for r in waiting) else POLL_SLOW


def ensure_timer():
    import bpy
    if not bpy.app.timers.is_registered(_tick):
        bpy.app.timers.register(_tick, first_interval=POLL_FAST)


def _on_load_pre(*_args):
    stop_all()  # the file closes: its viewports go away with it


def register():
    import bpy
    bpy.app.handlers.persistent(_on_load_pre)  # stays registered across file loads
    if _on_load_pre not in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.append(_on_load_pre)


def unregister():
    import bpy
    stop_all()
    if _on_load_pre in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(_on_load_pre)
    if bpy.app.timers.is_registered(_tick):
        bpy.app.timers.unregister(_tick)
