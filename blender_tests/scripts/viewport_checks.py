"""The viewport's logic without a window (bpy 5.0 module or `blender -b` 3.4): the view -> camera
mapping against F12's camera, a ViewportRender driven to its end, and what each depsgraph update
re-exports. Usage: viewport_checks.py CHECK TMPDIR; facts as JSON, assertions in test_viewport.py."""
import gc
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()
import bpy  # noqa: E402
import numpy as np  # noqa: E402

from scenes import cornell_box  # noqa: E402
from tools.blender_addon import enable_addon  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402

checks = _bootstrap.Checks()
check = checks.add


def addon():
    if "adrrs" not in sys.modules:
        enable_addon(prefer_installed=False)
    return sys.modules["adrrs"]


def camera_view(scene, depsgraph, viewport):
    """The ViewSpec a viewport looking through the scene camera with a region of the render's size has:
    the camera's own projection (what Blender's camera view draws when the frame fills the region)."""
    width, height = (int(v) for v in addon().export.render_size(scene.render))
    camera = scene.camera
    window = camera.calc_matrix_camera(depsgraph, x=width, y=height)
    view = camera.matrix_world.normalized().inverted()
    return viewport.ViewSpec(viewport._rows(view), viewport._rows(window), width, height,
                             camera.data.type != "ORTHO")


def render_core(core, core_scene, exported_camera, samples=16, seed=4):
    a = addon()
    settings = a.core_bridge.build_core_settings(core, {"samples": samples, "seed": seed, "roulette": "classic",
                                                        "max_depth": 8})
    image, _ = core.render(core_scene, a.core_bridge.build_core_camera(core, exported_camera), settings)
    return image


@check
def camera_mapping(tmp):
    """Per camera setup: the F12 camera and the view camera of the same view, their fields, and both
    renders of the Cornell box with the same seed (the same rays give the same image)."""
    a = addon()
    core = a.core_loader.core()
    scene = build_in_blender(cornell_box.build(48, 32))
    scene.render.engine = "ADRRS"
    setups = {
        "perspective": {},
        "vertical_fit_shift": {"sensor_fit": "VERTICAL", "shift_x": 0.12, "shift_y": -0.2, "lens": 30.0},
        "portrait_auto": {"resolution": (30, 46)},
        "orthographic_shift": {"type": "ORTHO", "ortho_scale": 2.6, "shift_x": 0.1, "clip_start": 0.5},
    }
    out = {}
    for name, setup in setups.items():
        cam = scene.camera.data
        cam.type = setup.get("type", "PERSP")
        cam.sensor_fit = setup.get("sensor_fit", "AUTO")
        cam.shift_x, cam.shift_y = setup.get("shift_x", 0.0), setup.get("shift_y", 0.0)
        cam.lens = setup.get("lens", 50.0)
        cam.ortho_scale = setup.get("ortho_scale", 7.0)
        cam.clip_start = setup.get("clip_start", 0.1)
        scene.render.resolution_x, scene.render.resolution_y = setup.get("resolution", (48, 32))
        depsgraph = bpy.context.evaluated_depsgraph_get()
        depsgraph.update()
        exported = a.export.export_scene(depsgraph)
        core_scene = a.core_bridge.build_core_scene(core, exported)
        f12 = exported.camera
        mapped = a.viewport.view_camera(camera_view(scene, depsgraph, a.viewport))
        ours, theirs = render_core(core, core_scene, f12), render_core(core, core_scene, mapped)

        def rays(c):
            cc = a.core_bridge.build_core_camera(core, c)
            return {"width": cc.width, "height": cc.height}
        out[name] = {"f12": rays(f12), "view": rays(mapped),
                     "max_abs_diff": float(np.abs(ours - theirs).max()),
                     "mean_f12": float(ours[..., :3].mean()), "mean_view": float(theirs[..., :3].mean()),
                     "different_pixels": float((np.abs(ours - theirs).max(axis=2) > 1e-4).mean())}
    return out


@check
def camera_border(tmp):
    """Looking through the camera with Output > Render Region on: the viewport renders the region inside
    the camera frame. view_spec() is fed a stand-in region whose view is the camera's own projection
    (what a viewport whose frame fills the region shows); its border and pixels against F12's border
    render of the same frame."""
    from types import SimpleNamespace
    a = addon()
    core = a.core_loader.core()
    scene = build_in_blender(cornell_box.build(64, 48))
    scene.render.engine = "ADRRS"
    r = scene.render
    r.use_border, r.use_crop_to_border = True, True
    r.border_min_x, r.border_max_x, r.border_min_y, r.border_max_y = 0.25, 0.75, 0.5, 1.0
    depsgraph = bpy.context.evaluated_depsgraph_get()
    depsgraph.update()
    view = camera_view(scene, depsgraph, a.viewport)
    from mathutils import Matrix
    window, view_matrix = Matrix(view.window_matrix), Matrix(view.view_matrix)
    region = SimpleNamespace(width=view.width, height=view.height)
    region_3d = SimpleNamespace(view_matrix=view_matrix, window_matrix=window, perspective_matrix=window @ view_matrix,
                                is_perspective=True, view_perspective="CAMERA")
    spec = a.viewport.view_spec(region, region_3d, SimpleNamespace(), scene)
    exported = a.export.export_scene(depsgraph)
    core_scene = a.core_bridge.build_core_scene(core, exported)
    mapped = a.viewport.view_camera(spec)
    ours, theirs = render_core(core, core_scene, exported.camera), render_core(core, core_scene, mapped)
    fx0, fy0, fx1, fy1 = exported.camera.border
    vx0, vy0, vx1, vy1 = mapped.border
    x0, y0, x1, y1 = max(fx0, vx0), max(fy0, vy0), min(fx1, vx1), min(fy1, vy1)
    a_crop = ours[y0 - fy0:y1 - fy0, x0 - fx0:x1 - fx0]
    b_crop = theirs[y0 - vy0:y1 - vy0, x0 - vx0:x1 - vx0]
    return {"f12_border": list(exported.camera.border), "view_border": list(mapped.border),
            "overlap_max_abs_diff": float(np.abs(a_crop - b_crop).max()), "overlap_pixels": int(a_crop.size // 4)}


@check
def panorama_view(tmp):
    """Looking through a panoramic camera: the viewport maps the panorama onto the camera frame, as Cycles
    does. A stand-in region twice the frame's size (the camera's projection halved, so the frame sits in
    its middle at the render's pixel size): its rays inside the frame against F12's."""
    from types import SimpleNamespace
    from mathutils import Matrix
    a = addon()
    core = a.core_loader.core()
    scene = build_in_blender(cornell_box.build(48, 32))
    scene.render.engine = "ADRRS"
    cam = scene.camera.data
    cam.type = "PANO"
    pano = cam if hasattr(cam, "panorama_type") else cam.cycles
    pano.panorama_type = "FISHEYE_EQUISOLID"
    cam.shift_x, cam.clip_start = 0.05, 0.3
    cam.update_tag()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    depsgraph.update()
    f12 = a.export.export_scene(depsgraph).camera
    view = camera_view(scene, depsgraph, a.viewport)
    window = Matrix(((0.5, 0, 0, 0), (0, 0.5, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))) @ Matrix(view.window_matrix)
    view_matrix = Matrix(view.view_matrix)
    region = SimpleNamespace(width=2 * view.width, height=2 * view.height)
    region_3d = SimpleNamespace(view_matrix=view_matrix, window_matrix=window, perspective_matrix=window @ view_matrix,
                                is_perspective=True, view_perspective="CAMERA")
    spec = a.viewport.view_spec(region, region_3d, SimpleNamespace(), scene)
    mapped = a.viewport.view_camera(spec)
    ys, xs = np.mgrid[0:view.height, 0:view.width] + 0.5
    inner = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, 0.5), np.full(xs.size, 0.5)], 1).astype(np.float32)
    outer = inner + np.array([view.width / 2, view.height / 2, 0, 0], np.float32)
    rays = core._core.testing.camera_rays
    _, d_f12, t_f12, v_f12 = rays(a.core_bridge.build_core_camera(core, f12), inner)
    _, d_view, t_view, v_view = rays(a.core_bridge.build_core_camera(core, mapped), outer)
    both = (v_f12 > 0) & (v_view > 0)
    return {"projection": mapped.projection, "frame": list(spec.frame), "size": [mapped.width, mapped.height],
            "valid_agree": float((v_f12 == v_view).mean()), "valid_share": float(both.mean()),
            "max_dir_diff": float(np.abs(d_f12[both] - d_view[both]).max()),
            "clip": [float(t_view[both][:, 0].min()), float(t_f12[both][:, 0].min())]}


@check
def gpu_api(tmp):
    """viewport_draw.py imports here and finds every GPU call it makes (there is no window to draw in)."""
    a = addon()
    import importlib
    draw = importlib.import_module(a.__name__ + ".viewport_draw")
    import gpu
    needed = {"gpu.types.Buffer": getattr(gpu.types, "Buffer", None),
              "gpu.types.GPUTexture": getattr(gpu.types, "GPUTexture", None),
              "gpu.state.blend_set": getattr(gpu.state, "blend_set", None),
              "draw_texture_2d": getattr(draw, "draw_texture_2d", None),
              **{f"RenderEngine.{name}": bpy.types.RenderEngine.bl_rna.functions.get(name)
                 for name in ("bind_display_space_shader", "unbind_display_space_shader", "update_stats")}}
    return {"missing": sorted(k for k, v in needed.items() if v is None)}


def run_to_end(render, timeout=60.0):
    """Poll a ViewportRender as the timer does until its full-resolution render is done."""
    shapes = []
    statuses = []
    t0 = time.monotonic()
    while render.busy() and time.monotonic() - t0 < timeout:
        if render.poll(wait=0.01):
            shapes.append(list(render.image.shape[:2]))
        statuses.append(render.status())
        time.sleep(0.005)
    return shapes, statuses


@check
def progressive(tmp):
    """A 320 x 240 view of the Cornell box with 24 viewport samples, ADRRS: coarse levels first, then the
    full resolution refining one sample per pixel per pass; training of 15% of the F12 samples."""
    a = addon()
    scene = build_in_blender(cornell_box.build(320, 240))
    scene.render.engine = "ADRRS"
    scene.adrrs.samples = 128
    scene.adrrs.viewport_samples = 24
    depsgraph = bpy.context.evaluated_depsgraph_get()
    render = a.viewport.ViewportRender()
    render.sync(depsgraph)
    render.set_view(camera_view(scene, depsgraph, a.viewport))
    shapes, statuses = run_to_end(render)
    stats = render.session.stats()
    image = render.image
    f12 = a.export.export_scene(depsgraph)
    core = a.core_loader.core()
    reference = render_core(core, a.core_bridge.build_core_scene(core, f12), f12.camera, samples=24, seed=9)
    counts_running = core.session_counts()
    render.stop()
    gc.collect()
    return {"shapes": shapes, "levels": a.viewport.levels(render.view), "spp": stats["samples_per_pixel"],
            "training_samples": stats["adrrs"]["training_samples"], "passes": stats["passes_done"],
            "decisions": stats["adrrs"]["decisions"], "statuses": list(dict.fromkeys(statuses)),
            "first_image_seconds": render.first_image_seconds, "error": render.error,
            "mean": float(image[..., :3].mean()), "reference_mean": float(reference[..., :3].mean()),
            "tile_means": tile_means(image), "reference_tile_means": tile_means(reference),
            "counts_before_stop": counts_running, "counts_after_stop": core.session_counts(),
            "settings": {k: render.values[k] for k in ("samples", "max_pass_samples")} if render.values else None}


def tile_means(image, tile=16):
    h, w = (image.shape[0] // tile) * tile, (image.shape[1] // tile) * tile
    return image[:h, :w, :3].reshape(h // tile, tile, w // tile, tile, 3).mean(axis=(1, 3)).tolist()


@check
def updates(tmp):
    """What each depsgraph update re-exports (update_log), in the order an artist edits."""
    a = addon()
    scene = build_in_blender(cornell_box.build(64, 64))
    scene.render.engine = "ADRRS"
    scene.adrrs.viewport_samples = 4
    depsgraph = bpy.context.evaluated_depsgraph_get()
    render = a.viewport.ViewportRender()
    steps = {}

    # view_update gets the depsgraph while its `updates` are valid: here, the depsgraph_update_post
    # handler Blender runs after evaluating an edit.
    def handler(_scene, graph):
        render.sync(graph)
    bpy.app.handlers.depsgraph_update_post.append(handler)

    def step(name, edit=lambda: None):
        synced = len(render.update_log)
        edit()
        bpy.context.view_layer.update()
        if len(render.update_log) == synced:  # nothing to evaluate: Blender calls no handler (nor view_update)
            render.sync(depsgraph)
        if render.view is None:
            render.set_view(camera_view(scene, depsgraph, a.viewport))
        run_to_end(render)
        entry = dict(render.update_log[-1])
        entry["error"] = render.error
        entry["mean"] = float(render.image[..., :3].mean()) if render.image is not None else None
        entry["restarts"] = render.restarts
        steps[name] = entry

    def move():
        bpy.data.objects["short_block"].location.x += 0.1

    def recolour():
        material = bpy.data.materials["red"]
        node = next(n for n in material.node_tree.nodes if n.type in ("BSDF_DIFFUSE", "BSDF_PRINCIPLED"))
        node.inputs[0].default_value = (0.05, 0.1, 0.7, 1.0)

    def edit_mesh():
        mesh = bpy.data.objects["floor"].data
        mesh.vertices[0].co.z += 0.01
        mesh.update()

    def settings():
        scene.adrrs.window_width = 9.0

    def camera_moved():
        scene.camera.location.x += 0.05  # the scene camera: the viewport renders its own view (set_view)

    step("first")
    builds = [core_scene_builds(render)]
    step("nothing", lambda: None)
    step("move", move)
    builds.append(core_scene_builds(render))
    step("recolour", recolour)
    builds.append(core_scene_builds(render))
    step("edit_mesh", edit_mesh)
    step("settings", settings)
    builds.append(core_scene_builds(render))
    step("camera_object", camera_moved)
    bpy.app.handlers.depsgraph_update_post.remove(handler)
    render.stop()
    return {"steps": steps, "geometry_builds": builds}


def core_scene_builds(render):
    return None if render.core_scene is None else render.core_scene.geometry_builds


if __name__ == "__main__":
    checks.run()
