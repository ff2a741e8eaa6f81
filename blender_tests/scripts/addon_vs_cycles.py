"""Render a scene of scenes/ with the ADRRS add-on or with Cycles (reference settings) to an EXR written by
Blender itself. Arguments: renderer (cycles | classic | adrrs), camera variant, scene module, output path,
width, height, samples, max_depth, seed.

Camera variants exercise the export's camera mapping against Cycles' own: 'default' (the scene's camera),
'vertical_shift' (portrait frame, vertical sensor fit, lens shift, 50 % resolution), 'ortho_border'
(orthographic, horizontal fit, a cropped render region), 'pixel_aspect' (pixels wider than high, on a
portrait grid, with a lens shift), and the panoramic cameras of PANORAMAS ('equirectangular': a shifted
window of longitudes and latitudes; 'fisheye': an equisolid fisheye on a landscape frame, its circle cut by
the frame's top and bottom; the other fisheyes, the mirror ball and a cubemap face)."""
import importlib
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _bootstrap  # noqa: E402

_bootstrap.add_core_to_path()

from _compare import render_and_report  # noqa: E402
from tools.blender_scene import build_in_blender  # noqa: E402


PANORAMAS = {"equirectangular": "EQUIRECTANGULAR", "equirectangular_bokeh": "EQUIRECTANGULAR",
             "fisheye": "FISHEYE_EQUISOLID", "fisheye_equidistant": "FISHEYE_EQUIDISTANT",
             "lens_polynomial": "FISHEYE_LENS_POLYNOMIAL", "mirrorball": "MIRRORBALL",
             "cubemap_face": "EQUIANGULAR_CUBEMAP_FACE", "central_cylindrical": "CENTRAL_CYLINDRICAL"}


def apply_variant(scene, variant):
    cam = scene.camera.data
    if variant == "vertical_shift":
        scene.render.resolution_x, scene.render.resolution_y = scene.render.resolution_y, scene.render.resolution_x * 2
        scene.render.resolution_percentage = 50
        cam.sensor_fit = "VERTICAL"
        cam.sensor_height = 24.0
        cam.lens = 30.0
        cam.shift_x, cam.shift_y = 0.12, -0.08
    elif variant == "ortho_border":
        cam.type = "ORTHO"
        cam.sensor_fit = "HORIZONTAL"
        cam.ortho_scale = 2.4
        scene.render.use_border = True
        scene.render.use_crop_to_border = True
        scene.render.border_min_x, scene.render.border_max_x = 0.15, 0.8
        scene.render.border_min_y, scene.render.border_max_y = 0.3, 0.95
    elif variant == "pixel_aspect":
        # Pixels twice as wide as high on a grid higher than wide: the frame (in square units) is wider
        # than high, so Auto fits the sensor horizontally, where the pixel grid alone would fit it
        # vertically; the shift is in units of that span.
        scene.render.resolution_y = scene.render.resolution_x * 3 // 2
        scene.render.pixel_aspect_x, scene.render.pixel_aspect_y = 2.0, 1.0
        cam.shift_x = 0.1
    elif variant in PANORAMAS:
        # Panoramic cameras: Blender 4+ keeps their settings on the camera, 3.x in its Cycles settings.
        cam.type = "PANO"
        pano = cam if hasattr(cam, "panorama_type") else cam.cycles
        pano.panorama_type = PANORAMAS[variant]
        if variant == "equirectangular":  # a window of the sphere around the box, shifted
            pano.longitude_min, pano.longitude_max = -1.1, 0.9
            pano.latitude_min, pano.latitude_max = -0.6, 0.8
            cam.shift_y = 0.05
        elif variant == "equirectangular_bokeh":  # scenes/bokeh.py's lens on a window around its squares
            pano.longitude_min, pano.longitude_max = -0.55, 0.55
            pano.latitude_min, pano.latitude_max = -0.4, 0.4
        elif variant == "fisheye":  # its circle cut by the frame's top and bottom
            pano.fisheye_lens, pano.fisheye_fov = 12.0, 2.6
            cam.sensor_width = 30.0
            scene.render.resolution_y = scene.render.resolution_x * 3 // 4
        elif variant == "fisheye_equidistant":
            pano.fisheye_fov = 2.2
            cam.shift_x = 0.06
        elif variant == "lens_polynomial":
            pano.fisheye_fov = 2.4
            pano.fisheye_polynomial_k0, pano.fisheye_polynomial_k1 = 0.0, -0.06
            pano.fisheye_polynomial_k2, pano.fisheye_polynomial_k3, pano.fisheye_polynomial_k4 = 0.0, -1e-5, 0.0
            cam.sensor_width = 36.0
        elif variant == "central_cylindrical":  # Blender 4.5+
            cam.central_cylindrical_range_u_min, cam.central_cylindrical_range_u_max = -0.9, 0.7
            cam.central_cylindrical_range_v_min, cam.central_cylindrical_range_v_max = -0.4, 0.9
            cam.central_cylindrical_radius = 1.3
        elif variant == "mirrorball":  # the whole sphere in the frame leaves the box a few pixels: a larger frame
            r = scene.render
            r.resolution_x, r.resolution_y = 2 * r.resolution_x, 2 * r.resolution_y
    elif variant != "default":
        raise SystemExit(f"unknown camera variant {variant}")


renderer, variant, name, out, width, height, samples, max_depth, seed = _bootstrap.script_args()
spec = importlib.import_module(f"scenes.{name}").build(int(width), int(height))
scene = build_in_blender(spec)
apply_variant(scene, variant)
render_and_report(scene, renderer, out, samples, max_depth, seed)
