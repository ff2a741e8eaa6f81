// Per-render settings: one definition of every knob, with the defaults users get.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "film.h"
#include "radiance_cache.h"

namespace adrrs {

enum class RouletteMode : uint8_t {
    None,     // paths end only at max_depth (or when nothing is reflected)
    Classic,  // survival probability min(1, max channel of the path weight) from rr_min_depth on
    Adrrs,    // adjoint-driven roulette and splitting (weight_window.h), trained in the first passes
};

struct RenderSettings {
    uint32_t samples = 64;          // samples per pixel
    uint64_t seed = 0;              // same seed -> bit-identical image, for any thread count
    uint32_t threads = 0;           // 0: all cores
    uint32_t max_depth = 16;        // maximum surface scatterings per path (Cycles' max bounces + 1)
    RouletteMode roulette = RouletteMode::Classic;
    uint32_t rr_min_depth = 3;      // scatterings before classic roulette may end a path
    PixelFilter filter = PixelFilter::Box;
    float filter_width = 1.f;       // pixels; Box ignores it, Blackman-Harris defaults to 1.5 in Python
    bool transparent_background = false;  // background contributes nothing; alpha = coverage
    uint64_t record_rays = 0;       // benchmark hook: keep the first N rays the tracer casts
    double time_limit = 0.0;        // seconds; 0 = none. The render stops (like cancel) when it is reached
    // Largest pass (samples per pixel added to the whole image at once; passes grow 1, 1, 2, 4, ... up to
    // it). Between passes the image is complete; the viewport uses 1 so it refines evenly.
    uint32_t max_pass_samples = 16;

    // ---- ADRRS (roulette = adrrs) ----
    float window_width = 5.f;            // s: the window spans [2I/(1+s), 2sI/(1+s)] of expected contribution
    uint32_t cache_resolution = 32;      // radiance cache cells along the longest axis of the scene bounds
    uint32_t cache_directions = 0;       // directional bins (K*K); 0 = automatic (1 for diffuse-only scenes)
    uint32_t cache_min_samples = 16;     // samples before a cache entry may be used
    float cache_max_megabytes = 256.f;   // memory cap of the cache (finer levels stop growing beyond it)
    float cache_max_relative_error = 0.3f;  // relative standard error above which an entry is not used
    float training_fraction = 0.15f;     // share of the samples spent training (they count in the image)
    float min_survival = 0.05f;          // roulette never keeps a path with lower probability
    float max_split = 8.f;               // split factor cap per vertex (8 measured better than 20: bench adrrs)
    uint32_t max_tree_copies = 1000;     // extra copies per camera sample; beyond it no more splitting
    uint32_t pixel_estimate_radius = 1;  // box filter radius (pixels) of the pixel estimate I
    float pixel_estimate_floor = 0.05f;  // I + floor * (image mean): a black pixel cannot force endless splits
    // Training ends after its first pass when less than this share of the light that pass found came
    // after more than one bounce: with direct light dominating, the decisions have little to win.
    float min_indirect_share = 0.05f;
    CachePoison cache_poison = CachePoison::None;  // test hook: corrupt the cache after each training pass
    float cache_poison_scale = 100.f;

    // Whether a cache trained under `o` is what training under these settings would build: everything but
    // the weight window and its caps (and the thread count, which never changes a result) must match.
    bool same_training(const RenderSettings& o) const {
        return samples == o.samples && seed == o.seed && max_depth == o.max_depth && roulette == o.roulette &&
               rr_min_depth == o.rr_min_depth && max_pass_samples == o.max_pass_samples && filter == o.filter &&
               filter_width == o.filter_width &&
               transparent_background == o.transparent_background && time_limit == o.time_limit &&
               cache_resolution == o.cache_resolution && cache_directions == o.cache_directions &&
               cache_min_samples == o.cache_min_samples && cache_max_megabytes == o.cache_max_megabytes &&
               cache_max_relative_error == o.cache_max_relative_error && training_fraction == o.training_fraction &&
               pixel_estimate_radius == o.pixel_estimate_radius && pixel_estimate_floor == o.pixel_estimate_floor &&
               cache_poison == o.cache_poison && cache_poison_scale == o.cache_poison_scale &&
               min_indirect_share == o.min_indirect_share;
    }

    uint32_t training_samples() const {
        if (roulette != RouletteMode::Adrrs) return 0;
        const double t = std::round(double(training_fraction) * samples);
        return uint32_t(std::min<double>(samples, std::max(1.0, t)));
    }

    void validate() const {
        auto fail = [](const std::string& what) { throw std::invalid_argument("settings: " + what); };
        if (samples == 0) fail("samples must be at least 1");
        if (samples > (1u << 24)) fail("samples above 16777216");
        if (max_depth > 1024) fail("max_depth above 1024");
        if (max_pass_samples < 1 || max_pass_samples > 4096) fail("max_pass_samples must be in [1, 4096]");
        if (threads > 1024) fail("threads above 1024");
        if (record_rays > (uint64_t(1) << 28)) fail("record_rays above 2^28");
        if (!(filter_width > 0.f && filter_width <= 16.f)) fail("filter_width must be in (0, 16] pixels");
        if (!(time_limit >= 0.0)) fail("time_limit must be >= 0 seconds");
        if (!(window_width > 1.f && window_width <= 1e9f)) fail("window_width must be in (1, 1e9]");
        if (cache_resolution < 1 || cache_resolution > 65536) fail("cache_resolution must be in [1, 65536]");
        const uint32_t k = uint32_t(std::lround(std::sqrt(double(cache_directions))));
        if (cache_directions > 1024 || k * k != cache_directions)
            fail("cache_directions must be 0 (automatic) or a square K*K <= 1024");
        if (cache_min_samples < 2) fail("cache_min_samples must be at least 2");
        if (!(cache_max_megabytes >= 0.01f && cache_max_megabytes <= 65536.f))
            fail("cache_max_megabytes must be in [0.01, 65536]");
        if (!(cache_max_relative_error > 0.f)) fail("cache_max_relative_error must be positive");
        if (!(training_fraction > 0.f && training_fraction <= 1.f)) fail("training_fraction must be in (0, 1]");
        if (!(min_survival > 0.f && min_survival <= 1.f)) fail("min_survival must be in (0, 1]");
        if (!(max_split >= 1.f && max_split <= 1000.f)) fail("max_split must be in [1, 1000]");
        if (max_tree_copies > 1000000) fail("max_tree_copies above 1000000");
        if (pixel_estimate_radius > 16) fail("pixel_estimate_radius above 16");
        if (!(pixel_estimate_floor >= 0.f && pixel_estimate_floor <= 100.f)) fail("pixel_estimate_floor must be in [0, 100]");
        if (!(cache_poison_scale >= 0.f)) fail("cache_poison_scale must be >= 0");
        if (!(min_indirect_share >= 0.f && min_indirect_share <= 1.f)) fail("min_indirect_share must be in [0, 1]");
    }
};

}  // namespace adrrs
