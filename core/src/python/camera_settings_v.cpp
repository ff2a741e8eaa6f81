// adrrs_core.Camera and adrrs_core.RenderSettings.
#include <nanobind/stl/vector.h>

#include "convert.h"

namespace adrrs::python {

void bind_camera_and_settings(nb::module_& m) {
    nb::class_<Camera> camera(m, "Camera");
    def_enum(camera, "projection", &Camera::projection, kProjections);
    def_enum(camera, "sensor_fit", &Camera::sensor_fit, kSensorFits);
    def_enum(camera, "panorama_type", &Camera::panorama, kPanoramaTypes,
             "With projection 'panoramic': how the frame maps to directions (Blender's Panorama Type).");
    camera.def(nb::init<>())
        .def_prop_rw(
            "matrix",
            [](const Camera& c) {
                std::vector<float> m(16, 0.f);
                for (int r = 0; r < 3; ++r)
                    for (int k = 0; k < 4; ++k) m[4 * r + k] = c.camera_to_world.m[r][k];
                m[15] = 1.f;
                return to_numpy(std::move(m), {4, 4});
            },
            [](Camera& c, nb::handle h) { c.camera_to_world = read_matrix(h, "matrix"); },
            "Camera-to-world 4x4 matrix (the camera looks down its local -Z, +Y up).")
        .def_rw("fov", &Camera::fov, "Field of view in radians across the sensor-fit axis.")
        .def_rw("ortho_scale", &Camera::ortho_scale)
        .def_rw("shift_x", &Camera::shift_x)
        .def_rw("shift_y", &Camera::shift_y)
        .def_rw("clip_start", &Camera::clip_start)
        .def_rw("clip_end", &Camera::clip_end)
        .def_rw("aperture_radius", &Camera::aperture_radius,
                "Depth of field: the lens radius in scene units (0: a pinhole; Blender's f-stop N gives "
                "focal length / (2 N), in metres for a lens in mm x 1e-3).")
        .def_rw("focus_distance", &Camera::focus_distance, "Distance of the sharp plane along the view axis.")
        .def_rw("aperture_blades", &Camera::aperture_blades, "Polygonal aperture corners (below 3: a disc).")
        .def_rw("aperture_rotation", &Camera::aperture_rotation, "Turn of the polygonal aperture, radians.")
        .def_rw("aperture_ratio", &Camera::aperture_ratio,
                "Anamorphic bokeh: the aperture's horizontal extent is divided by this.")
        .def_rw("width", &Camera::width)
        .def_rw("height", &Camera::height)
        .def_prop_rw(
            "panorama_frame",
            [](const Camera& c) {
                const float* f = c.panorama_frame;
                return std::make_tuple(f[0], f[1], f[2], f[3]);
            },
            [](Camera& c, std::tuple<float, float, float, float> f) {
                std::tie(c.panorama_frame[0], c.panorama_frame[1], c.panorama_frame[2], c.panorama_frame[3]) = f;
            },
            "Panoramas: where the image's left, bottom, right and top edges lie in the frame's unit square "
            "((0, 0, 1, 1) for a render; the viewport through the camera maps its region).")
        .def_rw("longitude_min", &Camera::longitude_min,
                "Equirectangular and central cylindrical: radians at the frame's left edge.")
        .def_rw("longitude_max", &Camera::longitude_max)
        .def_rw("latitude_min", &Camera::latitude_min, "Equirectangular: radians at the frame's bottom edge.")
        .def_rw("latitude_max", &Camera::latitude_max)
        .def_rw("cylinder_height_min", &Camera::cylinder_height_min,
                "Central cylindrical: the height at the frame's bottom over the cylinder's radius.")
        .def_rw("cylinder_height_max", &Camera::cylinder_height_max)
        .def_rw("fisheye_fov", &Camera::fisheye_fov, "Fisheye: the widest angle it sees, radians.")
        .def_rw("fisheye_lens", &Camera::fisheye_lens, "Equisolid fisheye: focal length in mm.")
        .def_rw("sensor_width", &Camera::sensor_width, "Equisolid and lens-polynomial fisheyes: frame width, mm.")
        .def_rw("sensor_height", &Camera::sensor_height)
        .def_prop_rw(
            "fisheye_polynomial",
            [](const Camera& c) {
                const float* k = c.fisheye_polynomial;
                return std::make_tuple(k[0], k[1], k[2], k[3], k[4]);
            },
            [](Camera& c, std::tuple<float, float, float, float, float> k) {
                std::tie(c.fisheye_polynomial[0], c.fisheye_polynomial[1], c.fisheye_polynomial[2],
                         c.fisheye_polynomial[3], c.fisheye_polynomial[4]) = k;
            },
            "Lens-polynomial fisheye: k0..k4, the angle from the view axis at r mm off centre being -sum k_i r^i.")
        .def_rw("pixel_aspect", &Camera::pixel_aspect,
                "A pixel's height over its width (Blender's pixel aspect Y / X; 1: square pixels).")
        .def_prop_rw(
            "border",
            [](const Camera& c) { return std::make_tuple(c.border_x0, c.border_y0, c.border_x1, c.border_y1); },
            [](Camera& c, std::tuple<uint32_t, uint32_t, uint32_t, uint32_t> b) {
                std::tie(c.border_x0, c.border_y0, c.border_x1, c.border_y1) = b;
            },
            "Pixel rectangle (x0, y0, x1, y1), raster coordinates with y down, x1/y1 exclusive; "
            "(0, 0, 0, 0) renders the whole frame.");

    // ---- Settings ----
    nb::class_<RenderSettings> settings(m, "RenderSettings");
    def_enum(settings, "roulette", &RenderSettings::roulette, kRoulette);
    def_enum(settings, "pixel_filter", &RenderSettings::filter, kFilters);
    def_enum(settings, "sample_pattern", &RenderSettings::sample_pattern, kSamplePatterns,
             "Where a camera sample's numbers come from: independent (PCG32) or sobol (each pixel's own "
             "Owen-scrambled Sobol sequence: less noise at the same samples where the first bounces decide).");
    def_enum(settings, "cache_poison", &RenderSettings::cache_poison, kPoison,
             "Test hook: corrupt the radiance cache after each training pass (none, zero, scale, nan, inf).");
    settings.def(nb::init<>())
        .def_rw("samples", &RenderSettings::samples)
        .def_rw("seed", &RenderSettings::seed)
        .def_prop_rw(
            "data_passes",
            [](const RenderSettings& s) {
                nb::list out;
                for (int p = 0; p < kDataPassCount; ++p)
                    if (s.data_passes & (1u << p)) out.append(kDataPassNames[p]);
                return out;
            },
            [](RenderSettings& s, const std::vector<std::string>& names) {
                uint32_t bits = 0;
                for (const std::string& name : names) {
                    int found = -1;
                    for (int p = 0; p < kDataPassCount; ++p)
                        if (name == kDataPassNames[p]) found = p;
                    if (found < 0) {
                        std::string known;
                        for (int p = 0; p < kDataPassCount; ++p)
                            known += std::string(p ? ", " : "") + kDataPassNames[p];
                        throw std::invalid_argument("data_passes: unknown pass '" + name + "' (known: " + known + ")");
                    }
                    bits |= 1u << found;
                }
                s.data_passes = bits;
            },
            "Data passes stored beside the image (names of adrrs_core.DATA_PASSES); read them with "
            "RenderSession.data_pass(name).")
        .def_rw("sample_offset", &RenderSettings::sample_offset,
                "First sample index this render draws (Cycles' Sample Offset): farm chunks of one frame with "
                "offsets 0, n, 2n, ... draw disjoint random numbers.")
        .def_rw("threads", &RenderSettings::threads)
        .def_rw("max_depth", &RenderSettings::max_depth)
        .def_rw("max_transparent_bounces", &RenderSettings::max_transparent_bounces,
                "Transparent surfaces (Transparent BSDF, alpha) a path and its shadow rays pass through; "
                "beyond them a surface is opaque (Cycles' Transparent Max Bounces).")
        .def_rw("rr_min_depth", &RenderSettings::rr_min_depth)
        .def_rw("filter_width", &RenderSettings::filter_width)
        .def_rw("transparent_background", &RenderSettings::transparent_background)
        .def_rw("record_rays", &RenderSettings::record_rays)
        .def_rw("batched", &RenderSettings::batched,
                "Passes that record nothing on a path's way back (every pass of none and classic, those after "
                "training in adrrs and ears) trace a tile's samples breadth first, their rays in packets; the "
                "same rays as depth first. False: depth first, one sample at a time.")
        .def_rw("time_limit", &RenderSettings::time_limit, "Seconds; 0 = no limit.")
        .def_rw("mist_start", &RenderSettings::mist_start, "Mist pass: distance from the camera where it starts.")
        .def_rw("mist_depth", &RenderSettings::mist_depth, "Mist pass: distance over which it rises from 0 to 1.")
        .def_rw("mist_falloff", &RenderSettings::mist_falloff,
                "Mist pass: falloff exponent (2 quadratic, 1 linear, 0.5 inverse quadratic, as Blender's menu).")
        .def_rw("max_pass_samples", &RenderSettings::max_pass_samples,
                "Largest pass in samples per pixel (passes grow 1, 1, 2, 4, ... up to it).")
        .def_rw("adaptive_threshold", &RenderSettings::adaptive_threshold,
                "Adaptive sampling: a pixel whose noise estimate is below this stops receiving samples (Cycles' "
                "Noise Threshold; 0 = off).")
        .def_rw("adaptive_min_samples", &RenderSettings::adaptive_min_samples,
                "Adaptive sampling: samples every pixel gets before it may stop (0 = automatic).")
        .def_rw("window_width", &RenderSettings::window_width)
        .def_rw("cache_resolution", &RenderSettings::cache_resolution,
                "Radiance cache cells along the longest axis of the scene bounds.")
        .def_rw("cache_directions", &RenderSettings::cache_directions)
        .def_rw("cache_min_samples", &RenderSettings::cache_min_samples)
        .def_rw("cache_max_megabytes", &RenderSettings::cache_max_megabytes)
        .def_rw("cache_max_relative_error", &RenderSettings::cache_max_relative_error)
        .def_rw("training_fraction", &RenderSettings::training_fraction)
        .def_rw("min_survival", &RenderSettings::min_survival,
                "Lowest survival probability of the learned modes' roulette; 0 (default): the mode's own, "
                "survival_floor.")
        .def_prop_ro("survival_floor", &RenderSettings::survival_floor,
                     "The survival probability adrrs / ears decisions never go below: min_survival, or with 0 "
                     "0.05 for adrrs and 0.25 for ears.")
        .def_rw("max_split", &RenderSettings::max_split)
        .def_rw("max_tree_copies", &RenderSettings::max_tree_copies)
        .def_rw("pixel_estimate_radius", &RenderSettings::pixel_estimate_radius)
        .def_rw("pixel_estimate_floor", &RenderSettings::pixel_estimate_floor)
        .def_rw("pixel_estimate_refresh", &RenderSettings::pixel_estimate_refresh)
        .def_rw("min_indirect_share", &RenderSettings::min_indirect_share)
        .def_rw("cache_poison_scale", &RenderSettings::cache_poison_scale)
        .def_rw("guiding", &RenderSettings::guiding,
                "Path guiding: learn where light comes from in the training passes and sample directions from it.")
        .def_rw("guiding_fraction", &RenderSettings::guiding_fraction,
                "Share of scattering directions drawn from the guiding distribution (the rest from the BSDF) "
                "until a region has learned its own share (0 to 0.9, the least estimated second moment).")
        .def_rw("guiding_learn_fraction", &RenderSettings::guiding_learn_fraction,
                "Share of the samples (and of the time limit) in which the guide learns; frozen after.")
        .def_rw("guiding_poison", &RenderSettings::guiding_poison,
                "Test hook: sample the learned guiding distribution mirrored (a deliberately wrong guide).")
        .def_rw("guiding_adjoint", &RenderSettings::guiding_adjoint,
                "With guiding and ADRRS: the weight window also takes the guide's incident radiance estimate "
                "along the ray (the larger of it and the cache's).");
}

}  // namespace adrrs::python
