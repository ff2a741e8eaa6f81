"""Drawing a viewport image with Blender's GPU module (Blender 3.4 to 5.0).

The image goes up as a half-float RGBA texture in scene-linear colour and is drawn between the engine's
bind_display_space_shader / unbind_display_space_shader, so Blender's colour management (view
transform, look, exposure, gamma, display device) applies to it as to Cycles' viewport. Alpha is
premultiplied (Film > Transparent shows the viewport's background through it).
"""
from __future__ import annotations

import gpu
import numpy as np
from gpu_extras.presets import draw_texture_2d


class DisplayTexture:
    """The GPU copy of a ViewportRender's newest image; uploaded again only when the image changed."""

    def __init__(self):
        self.serial = None
        self.texture = None

    def update(self, pixels: np.ndarray, serial: int):
        if serial == self.serial and self.texture is not None:
            return
        height, width = pixels.shape[:2]
        rows_up = np.ascontiguousarray(pixels[::-1], dtype=np.float32)  # GPU textures start at the bottom row
        buffer = gpu.types.Buffer("FLOAT", width * height * 4, rows_up.reshape(-1))
        self.texture = gpu.types.GPUTexture((width, height), format="RGBA16F", data=buffer)
        self.serial = serial

    def draw(self, engine, scene, rect, region_height: int):
        """Draw over rect = (x0, y0, x1, y1) region pixels, y down."""
        x0, y0, x1, y1 = rect
        gpu.state.blend_set("ALPHA_PREMULT")
        engine.bind_display_space_shader(scene)
        draw_texture_2d(self.texture, (x0, region_height - y1), x1 - x0, y1 - y0)
        engine.unbind_display_space_shader()
        gpu.state.blend_set("NONE")
