"""Render passes beside Combined: which ones the view layer asks for, declared to Blender under Cycles'
names (so the compositor's Render Layers node, multilayer EXR and farm scripts find them where they
expect), and filled from the core's data passes (core/src/data_passes.h)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import cryptomatte


@dataclass(frozen=True)
class RenderPass:
    core: str        # the core's data pass (adrrs_core.DATA_PASSES)
    name: str        # Blender's pass name (as Cycles names it)
    channel_ids: str  # one letter per channel
    kind: str        # register_pass type: 'VALUE' | 'VECTOR' | 'COLOR'
    toggle: str      # the view layer property that turns it on ("adrrs." for ours)
    group: str = "Data"  # the heading its toggle stands under in the Passes panel
    legacy_name: str = ""  # Blender's name before 5.0, where it differed (Cycles' short names)
    part: int = -1  # Cryptomatte: which of the core pass's rank pairs this Blender pass holds (-1: all of it)

    def blender_name(self, version) -> str:
        """The pass's name in the Blender of this version (bpy.app.version)."""
        return self.legacy_name if self.legacy_name and tuple(version) < (5, 0, 0) else self.name


def _light_passes(kind: str, short: str) -> tuple:
    """Direct, Indirect and Color of one kind of scattering, as Cycles names and toggles them."""
    return tuple(RenderPass(f"{kind.lower()}_{part.lower()}", f"{kind} {part}", "RGB", "COLOR",
                            f"use_pass_{kind.lower()}_{part.lower()}", kind, short + suffix)
                 for part, suffix in (("Direct", "Dir"), ("Indirect", "Ind"), ("Color", "Col")))


_VIEWS = "adrrs.use_pass_adrrs_views"
# Every pass the engine writes besides Combined, once.
PASSES = (
    RenderPass("depth", "Depth", "Z", "VALUE", "use_pass_z"),
    RenderPass("mist", "Mist", "Z", "VALUE", "use_pass_mist"),
    RenderPass("normal", "Normal", "XYZ", "VECTOR", "use_pass_normal"),
    RenderPass("position", "Position", "XYZ", "VECTOR", "use_pass_position"),
    RenderPass("denoising_normal", "Denoising Normal", "XYZ", "VECTOR", "adrrs.use_pass_denoising_data"),
    RenderPass("denoising_albedo", "Denoising Albedo", "RGB", "COLOR", "adrrs.use_pass_denoising_data"),
    # Light (core/src/data_passes.h): Combined = the Colors x (Direct + Indirect), plus Emission and
    # Environment (which stays in its pass when the film is transparent, as in Cycles).
    *_light_passes("Diffuse", "Diff"),
    *_light_passes("Glossy", "Gloss"),
    *_light_passes("Transmission", "Trans"),
    RenderPass("emission", "Emission", "RGB", "COLOR", "use_pass_emit", "Other", "Emit"),
    RenderPass("environment", "Environment", "RGB", "COLOR", "use_pass_environment", "Other", "Env"),
    # Cryptomatte (cryptomatte.py): each kind's ranks in three RGBA passes, as Cycles writes them.
    *(RenderPass(f"cryptomatte_{kind.lower()}", f"Crypto{kind}{p:02d}", "RGBA", "COLOR",
                 f"use_pass_cryptomatte_{kind.lower()}", "Cryptomatte", part=p)
      for kind in ("Object", "Material") for p in range(cryptomatte.PASSES)),
    # What ADRRS decided (data_passes.h): none of Cycles' passes, so our names.
    RenderPass("adrrs_adjoint", "ADRRS Adjoint", "RGB", "COLOR", _VIEWS, "ADRRS"),
    RenderPass("adrrs_pixel_estimate", "ADRRS Pixel Estimate", "X", "VALUE", _VIEWS, "ADRRS"),
    RenderPass("adrrs_split_factor", "ADRRS Split Factor", "X", "VALUE", _VIEWS, "ADRRS"),
    RenderPass("adrrs_survival", "ADRRS Survival", "X", "VALUE", _VIEWS, "ADRRS"),
    RenderPass("adrrs_tree_size", "ADRRS Tree Size", "X", "VALUE", _VIEWS, "ADRRS"),
    RenderPass("adrrs_fallbacks", "ADRRS Fallbacks", "X", "VALUE", _VIEWS, "ADRRS"),
)


def toggle_property(view_layer, toggle: str):
    """(the data holding a pass's toggle, the property name): the view layer itself, or its `adrrs`."""
    owner, _, name = toggle.rpartition(".")
    return (getattr(view_layer, owner) if owner else view_layer), name


def enabled(view_layer) -> list:
    """The RenderPass entries this view layer asks for."""
    return [p for p in PASSES if getattr(*toggle_property(view_layer, p.toggle))]


# With denoising on, the image before it (Cycles' name and layout).
NOISY_IMAGE = "Noisy Image"
# What the denoiser is guided by.
DENOISER_GUIDES = ("denoising_albedo", "denoising_normal")


# World -> Mist Pass -> Falloff, as the core's exponent (Cycles' mapping).
MIST_FALLOFF = {"QUADRATIC": 2.0, "LINEAR": 1.0, "INVERSE_QUADRATIC": 0.5}


def mist_settings(scene) -> dict:
    """The core's mist fields from the world's Mist Pass settings (Blender's defaults without a world)."""
    mist = scene.world.mist_settings if scene.world else None
    if mist is None:
        return {"mist_start": 5.0, "mist_depth": 25.0, "mist_falloff": 2.0}
    return {"mist_start": float(mist.start), "mist_depth": float(mist.depth),
            "mist_falloff": MIST_FALLOFF[mist.falloff]}


def pass_name(render_pass: RenderPass) -> str:
    """The pass's name in the running Blender."""
    import bpy
    return render_pass.blender_name(bpy.app.version)


def cryptomatte_layer(view_layer_name: str, core: str) -> str:
    """The Cryptomatte layer a core pass makes: '<view layer>.CryptoObject' or '.CryptoMaterial'."""
    return f"{view_layer_name}.Crypto{core.rpartition('_')[2].title()}"


def cryptomatte_names(core: str, exported) -> list:
    """What the core's Cryptomatte indices count: the instances' objects, or the materials."""
    return list(exported.instance_names) if core == "cryptomatte_object" else [m.name for m in exported.materials]


def blender_values(render_pass: RenderPass, core_image: np.ndarray, exported) -> np.ndarray:
    """What a Blender pass holds, from its core pass's image (H, W, channels)."""
    if render_pass.part < 0:
        return core_image
    return cryptomatte.blender_passes(core_image, cryptomatte_names(render_pass.core, exported))[render_pass.part]


def metadata(view_layer, exported) -> dict:
    """The frame metadata of the enabled Cryptomatte layers (the Cryptomatte node finds them by it)."""
    fields = {}
    for core in dict.fromkeys(p.core for p in enabled(view_layer) if p.part >= 0):
        fields.update(cryptomatte.metadata(cryptomatte_layer(view_layer.name, core), cryptomatte_names(core, exported)))
    return fields


def register(engine, scene, view_layer) -> None:
    """RenderEngine.update_render_passes: the passes our results carry (the compositor's sockets)."""
    engine.register_pass(scene, view_layer, "Combined", 4, "RGBA", "COLOR")
    for p in enabled(view_layer):
        engine.register_pass(scene, view_layer, pass_name(p), len(p.channel_ids), p.channel_ids, p.kind)
    if scene.adrrs.use_denoising:
        engine.register_pass(scene, view_layer, NOISY_IMAGE, 4, "RGBA", "COLOR")


def to_blender_pixels(values: np.ndarray) -> np.ndarray:
    """A core data pass (H, W, channels), rows top to bottom -> Blender's layout (W*H, channels), rows
    bottom to top."""
    return np.ascontiguousarray(values[::-1].reshape(-1, values.shape[2]), dtype=np.float32)


def core_passes(view_layer, denoising: bool) -> list:
    """The core data passes the enabled passes (and the denoiser, when on) are made from."""
    return sorted({p.core for p in enabled(view_layer)} | (set(DENOISER_GUIDES) if denoising else set()))
