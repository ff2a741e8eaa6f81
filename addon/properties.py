"""The render settings artists and scripts set: ``scene.adrrs`` (saved in the .blend).

The identifiers are a public interface (pipeline scripts set them): keep them stable. Each maps onto one
field of the core's ``RenderSettings`` (``core_settings_values`` below; ``viewport_samples`` is the
viewport's ``samples``).
"""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty

RR_MODES = (
    ("NONE", "None", "No Russian roulette: paths end only at the maximum depth (slow, the baseline)"),
    ("CLASSIC", "Classic", "Classic Russian roulette driven by the path throughput"),
    ("ADRRS", "ADRRS", "Adjoint-driven Russian roulette and splitting: a radiance cache trained in the first "
                       "samples decides where paths are worth following (interiors lit through openings)"),
    ("EARS", "EARS", "Efficiency-aware Russian roulette and splitting: the first samples learn how much each "
                     "region's light varies and what following it costs, and paths split where that pays "
                     "most per second"),
)
# The modes that train a radiance cache in the first samples (the cache settings apply to them).
LEARNED_RR_MODES = ("ADRRS", "EARS")

SAMPLE_PATTERNS = (
    ("INDEPENDENT", "Independent", "Every random number independent of the others"),
    ("SOBOL", "Sobol", "Each pixel's own scrambled Sobol sequence (as Cycles' Sobol-Burley): its samples cover the "
     "pixel, the lens and the first two bounces' light and directions evenly, so edges, depth of field and "
     "direct light are less noisy at the same samples"),
)
PIXEL_FILTERS = (
    ("BOX", "Box", "Each sample counts for the pixel it falls in (what Cycles' Box filter does)"),
    ("BLACKMAN_HARRIS", "Blackman-Harris", "Smooth filter spanning neighbouring pixels (Cycles' default)"),
)


class ADRRSRenderSettings(bpy.types.PropertyGroup):
    samples: IntProperty(
        name="Samples", default=128, min=1, max=1 << 24, soft_max=8192,
        description="Samples per pixel; the render stops when every pixel has them (or at the time limit)")
    viewport_samples: IntProperty(
        name="Viewport Samples", default=1024, min=0, max=1 << 24, soft_max=8192,
        description="Samples per pixel in the 3D viewport's Rendered shading; 0 = keep refining until the view "
                    "changes or Rendered shading is left")
    use_denoising: BoolProperty(
        name="Denoise", default=False,
        description="Denoise the final render with Intel Open Image Denoise, guided by the albedo and normal "
                    "of what the camera sees; the noisy image stays available as the Noisy Image pass")
    use_adaptive_sampling: BoolProperty(
        name="Noise Threshold", default=False,
        description="Adaptive sampling: pixels whose noise is below the threshold stop receiving samples, so "
                    "the time goes where the image is still noisy (off by default: then every pixel gets all "
                    "its samples and the render is the unbiased estimate; on, it is very slightly biased)")
    adaptive_threshold: FloatProperty(
        name="Noise Threshold", default=0.01, min=0.0001, max=1.0, soft_min=0.001, soft_max=0.1, precision=4,
        description="Noise level at which a pixel stops (Cycles' Noise Threshold: lower is cleaner and slower)")
    adaptive_min_samples: IntProperty(
        name="Min Samples", default=0, min=0, max=1 << 24, soft_max=4096,
        description="Samples every pixel gets before it may stop (0 = automatic, from the threshold)")
    time_limit: FloatProperty(
        name="Time Limit", default=0.0, min=0.0, soft_max=3600.0, subtype="TIME_ABSOLUTE", unit="TIME_ABSOLUTE",
        description="Stop rendering after this many seconds (0 = no limit); training counts in the time")
    max_depth: IntProperty(
        name="Max Depth", default=16, min=1, max=1024, soft_max=128,
        description="Maximum number of surface scatterings of a path (Cycles' Max Bounces + 1)")
    max_transparent_bounces: IntProperty(
        name="Transparent Bounces", default=8, min=0, max=1024,
        description="Transparent surfaces (Transparent BSDF, Alpha, cut-outs) a path and its shadows pass "
                    "through before the next one counts as opaque (Cycles' Transparent Max Bounces)")
    rr_mode: EnumProperty(
        name="Russian Roulette", items=RR_MODES, default="ADRRS",
        description="How paths are ended early (roulette) or multiplied (splitting); all modes give the same "
                    "image on average, they differ in noise per second")
    cache_resolution: IntProperty(
        name="Cache Resolution", default=16, min=1, max=65536, soft_max=512,
        description="Radiance cache cells along the longest side of the scene's bounding box. Finer caches "
                    "resolve light better but need more training samples")
    window_width: FloatProperty(
        name="Window Width", default=5.0, min=1.0001, max=1e9, soft_min=1.5, soft_max=50.0,
        description="Width s of the weight window: paths whose expected contribution is within a factor of s "
                    "around the pixel value pass unchanged; below are rouletted, above are split")
    use_guiding: BoolProperty(
        name="Path Guiding", default=False,
        description="Learn where light comes from and send scattered rays there, as many as each region "
                    "learns pays (the image stays the same on average). Pays off with ADRRS in interiors lit "
                    "through openings; slower where light is easy to find")
    training_budget: FloatProperty(
        name="Training Budget", default=0.15, min=0.01, max=1.0, subtype="FACTOR",
        description="Share of the samples (and of the time limit) spent training the radiance cache. "
                    "Training samples are unbiased and stay in the image")
    seed: IntProperty(
        name="Seed", default=0, min=0,
        description="Random seed; the same seed renders the same image on any number of threads")
    sample_offset: IntProperty(
        name="Sample Offset", default=0, min=0, max=1 << 30,
        description="Number of samples to skip when starting the render (as Cycles' Sample Offset): workers of "
                    "a render farm rendering one frame with offsets 0, n, 2n, ... draw different samples, and "
                    "`build.py merge` averages their images into one")
    # Sobol by default: with ADRRS it was more efficient on every bench scene (README, "Sample patterns").
    sample_pattern: EnumProperty(
        name="Pattern", items=SAMPLE_PATTERNS, default="SOBOL",
        description="Where each sample's random numbers come from; both give the same image on average")
    pixel_filter: EnumProperty(
        name="Pixel Filter", items=PIXEL_FILTERS, default="BOX",
        description="Reconstruction filter of the film")
    filter_width: FloatProperty(
        name="Filter Width", default=1.5, min=0.01, max=16.0, subtype="PIXEL",
        description="Width of the Blackman-Harris filter in pixels")
    # Advanced: the caps that keep ADRRS bounded where the cache is wrong.
    max_split: FloatProperty(
        name="Max Split", default=8.0, min=1.0, max=1000.0, soft_max=64.0,
        description="Most copies one path vertex may split into")
    min_survival: FloatProperty(
        name="Min Survival", default=0.0, min=0.0, max=1.0, subtype="FACTOR",
        description="Lowest survival probability roulette may give a path (bounds the weight of survivors); "
                    "0: each mode's own (0.05 for ADRRS, 0.25 for EARS)")
    max_tree_copies: IntProperty(
        name="Max Copies per Sample", default=1000, min=0, max=1000000,
        description="Most extra paths one camera sample may split into; beyond it paths stop splitting")
    cache_max_megabytes: FloatProperty(
        name="Cache Memory", default=256.0, min=0.01, max=65536.0, soft_max=4096.0,
        description="Memory cap of the radiance cache in MiB; finer levels stop growing beyond it")


class ADRRSViewLayerSettings(bpy.types.PropertyGroup):
    use_pass_denoising_data: BoolProperty(
        name="Denoising Data", default=False,
        description="Denoising Albedo and Denoising Normal passes (what a denoiser, such as the compositor's "
                    "Denoise node, takes beside the noisy image)")
    use_pass_adrrs_views: BoolProperty(
        name="ADRRS Views", default=False,
        description="What the roulette decided per pixel (ADRRS and EARS): the cached adjoint at the first hit, "
                    "the pixel estimate I, the mean split factor and survival probability of the decisions, "
                    "the path-tree size and the share of decisions that fell back to classic roulette")


def core_settings_values(props, render) -> dict:
    """The RenderSettings field values for these properties and Blender's render settings."""
    threads = render.threads if render.threads_mode == "FIXED" else 0
    return {
        "samples": int(props.samples),
        "adaptive_threshold": float(props.adaptive_threshold) if props.use_adaptive_sampling else 0.0,
        "adaptive_min_samples": int(props.adaptive_min_samples),
        "time_limit": float(props.time_limit),
        "max_depth": int(props.max_depth),
        "max_transparent_bounces": int(props.max_transparent_bounces),
        "roulette": props.rr_mode.lower(),
        "cache_resolution": int(props.cache_resolution),
        "window_width": float(props.window_width),
        "training_fraction": float(props.training_budget),
        "guiding": bool(props.use_guiding),
        "seed": int(props.seed),
        "sample_offset": int(props.sample_offset),
        "sample_pattern": props.sample_pattern.lower(),
        "pixel_filter": props.pixel_filter.lower(),
        "filter_width": float(props.filter_width) if props.pixel_filter != "BOX" else 1.0,
        "max_split": float(props.max_split),
        "min_survival": float(props.min_survival),
        "max_tree_copies": int(props.max_tree_copies),
        "cache_max_megabytes": float(props.cache_max_megabytes),
        "threads": int(threads),
        "transparent_background": bool(render.film_transparent),
    }


classes = (ADRRSRenderSettings, ADRRSViewLayerSettings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.adrrs = PointerProperty(type=ADRRSRenderSettings, name="ADRRS",
                                            description="ADRRS render settings")
    bpy.types.ViewLayer.adrrs = PointerProperty(type=ADRRSViewLayerSettings, name="ADRRS",
                                                description="ADRRS view layer settings (passes)")


def unregister():
    del bpy.types.ViewLayer.adrrs
    del bpy.types.Scene.adrrs
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
