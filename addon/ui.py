"""Render Properties panels for ``scene.adrrs``, laid out as Cycles lays out its own: labels in a left
column, fields on the right (Blender's property split), so labels are not cut off at the default
Properties editor width.

Every property of ``ADRRSRenderSettings`` is drawn by exactly one panel here; the panel tests
(`blender_tests/test_ui.py`) check that with a recording layout and in a real Blender window.
"""
import bpy

from . import passes
from .properties import LEARNED_RR_MODES


def property_split(layout):
    """Blender's property-split layout (labels left, fields right), without animation decorators."""
    layout.use_property_split = True
    layout.use_property_decorate = False
    return layout


class ADRRSPanel:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"
    COMPAT_ENGINES = {"ADRRS"}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES


class ADRRS_PT_sampling(ADRRSPanel, bpy.types.Panel):
    bl_label = "Sampling"

    def draw(self, context):
        layout = property_split(self.layout)
        props = context.scene.adrrs
        col = layout.column(align=True)  # "Render" and "Viewport" samples, as Cycles 2.8x labelled them
        col.prop(props, "samples", text="Render")
        col.prop(props, "viewport_samples", text="Viewport")
        # Cycles' layout: the checkbox as the heading of its threshold, Min Samples below it.
        row = layout.row(heading="Noise Threshold")
        row.prop(props, "use_adaptive_sampling", text="")
        sub = row.row()
        sub.active = props.use_adaptive_sampling
        sub.prop(props, "adaptive_threshold", text="")
        col = layout.column()
        col.active = props.use_adaptive_sampling
        col.prop(props, "adaptive_min_samples")
        layout.prop(props, "use_denoising")
        col = layout.column()
        col.prop(props, "time_limit")
        col.prop(props, "seed")
        col.prop(props, "sample_pattern")
        col.prop(props, "sample_offset")
        col.prop(props, "max_depth")
        col.prop(props, "max_transparent_bounces", text="Transparent")  # as Cycles' Max Bounces panel


class ADRRS_PT_roulette(ADRRSPanel, bpy.types.Panel):
    bl_label = "Roulette and Splitting"

    def draw(self, context):
        layout = property_split(self.layout)
        props = context.scene.adrrs
        layout.prop(props, "rr_mode", text="Roulette")
        col = layout.column()
        col.active = props.rr_mode == "ADRRS"  # EARS has no window: its factor is the efficiency optimum
        col.prop(props, "window_width")
        layout.prop(props, "use_guiding")
        col = layout.column()
        col.active = props.rr_mode in LEARNED_RR_MODES or props.use_guiding  # all learn in the training passes
        col.prop(props, "training_budget", text="Training")


class ADRRS_PT_cache(ADRRSPanel, bpy.types.Panel):
    bl_label = "Radiance Cache"
    bl_parent_id = "ADRRS_PT_roulette"

    def draw(self, context):
        layout = property_split(self.layout)
        props = context.scene.adrrs
        layout.active = props.rr_mode in LEARNED_RR_MODES
        col = layout.column()
        col.prop(props, "cache_resolution", text="Resolution")
        col.prop(props, "cache_max_megabytes", text="Memory")


class ADRRS_PT_advanced(ADRRSPanel, bpy.types.Panel):
    bl_label = "Advanced"
    bl_parent_id = "ADRRS_PT_roulette"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = property_split(self.layout)
        props = context.scene.adrrs
        layout.active = props.rr_mode in LEARNED_RR_MODES
        col = layout.column()
        col.prop(props, "max_split")
        col.prop(props, "min_survival")
        col.prop(props, "max_tree_copies", text="Max Copies")


class ADRRS_PT_film(ADRRSPanel, bpy.types.Panel):
    bl_label = "Film"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = property_split(self.layout)
        props = context.scene.adrrs
        layout.prop(props, "pixel_filter")
        row = layout.row()
        row.active = props.pixel_filter != "BOX"
        row.prop(props, "filter_width")
        layout.prop(context.scene.render, "film_transparent", text="Transparent")


class ADRRS_PT_performance(ADRRSPanel, bpy.types.Panel):
    bl_label = "Performance"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = property_split(self.layout)
        render = context.scene.render
        col = layout.column()
        col.prop(render, "threads_mode")
        sub = col.column()
        sub.enabled = render.threads_mode == "FIXED"
        sub.prop(render, "threads")
        # Blender's own switch (Cycles uses it too): keep the exported scene, BVH and training between
        # renders; only what changed is read again.
        col.prop(render, "use_persistent_data", text="Persistent Data")


class ADRRS_PT_passes(ADRRSPanel, bpy.types.Panel):
    """View Layer Properties -> Passes: the data passes ADRRS writes (Blender's own Passes panel lists
    EEVEE's, which ADRRS does not make)."""
    bl_label = "Passes"
    bl_context = "view_layer"

    def draw(self, context):
        layout = property_split(self.layout)
        for group in dict.fromkeys(p.group for p in passes.PASSES):
            col = layout.column(heading=group, align=True)
            # Passes sharing a toggle (Denoising Data, ADRRS Views) show it once.
            for toggle in dict.fromkeys(p.toggle for p in passes.PASSES if p.group == group):
                data, name = passes.toggle_property(context.view_layer, toggle)
                col.prop(data, name, text=PASS_LABELS[name])


# The labels Cycles' Passes panel gives these toggles (and ours, beside them).
PASS_LABELS = {"use_pass_z": "Z", "use_pass_mist": "Mist", "use_pass_normal": "Normal",
               "use_pass_position": "Position", "use_pass_denoising_data": "Denoising Data",
               "use_pass_emit": "Emission", "use_pass_environment": "Environment", "use_pass_adrrs_views": "Views",
               "use_pass_cryptomatte_object": "Object", "use_pass_cryptomatte_material": "Material",
               **{f"use_pass_{kind}_{part}": part.title() for kind in ("diffuse", "glossy", "transmission")
                  for part in ("direct", "indirect", "color")}}


classes = (ADRRS_PT_sampling, ADRRS_PT_roulette, ADRRS_PT_cache, ADRRS_PT_advanced, ADRRS_PT_film,
           ADRRS_PT_performance, ADRRS_PT_passes)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
