// Per-render settings: one definition of every knob, with the defaults users get.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "data_passes.h"
#include "film.h"
#include "radiance_cache.h"
#include "sample_sequence.h"

namespace adrrs {

enum class RouletteMode : uint8_t {
    None,  // paths end only at max_depth (or when nothing is reflected)
    Classic,  // survival probability min(1, max channel of the path weight) from rr_min_depth on
    Adrrs,  // adjoint-driven roulette and splitting (weight_window.h), trained in the first passes
    Ears,  // efficiency-aware roulette and splitting (efficiency_aware.h), trained likewise
};

// The modes that train the radiance cache and the pixel estimate in the first passes.
inline bool trains_cache(RouletteMode m) { return m == RouletteMode::Adrrs || m == RouletteMode::Ears; }

// Every setting, once: X(type, field, default, role). The role says what a change does to a trained
// radiance cache (RenderSession's `prior`): `training` - it would be trained differently, so a cache
// trained under other values is not reused; `window` - only what happens after training reads it (the
// weight window and its caps, adaptive sampling);
// `run` - it never changes the result (thread count, benchmark hooks). same_training() compares every
// `training` field, so a new setting cannot be forgotten there: it has to say its role here.
#define ADRRS_RENDER_SETTINGS(X)                                                                               \
    X(uint32_t, samples, 64, training) /* samples per pixel */                                                 \
    X(uint64_t, seed, 0, training) /* same seed -> bit-identical image, any thread count */                    \
    /* First sample index drawn (Cycles' Sample Offset): farm chunks of one frame with offsets 0, n, 2n,  */   \
    /* ... draw disjoint random numbers, each trains its own cache, and their mean is one longer render. */    \
    X(uint64_t, sample_offset, 0, training)                                                                    \
    X(uint32_t, threads, 0, run) /* 0: all cores */                                                            \
    X(uint32_t, max_depth, 16, training) /* surface scatterings per path (Cycles' bounces + 1) */              \
    X(uint32_t, max_transparent_bounces, 8, training) /* transparent surfaces a ray passes */                  \
    X(RouletteMode, roulette, RouletteMode::Classic, training)                                                 \
    X(uint32_t, rr_min_depth, 3, training) /* scatterings before classic roulette may end a path */            \
    X(PixelFilter, filter, PixelFilter::Box, training)                                                         \
    X(SamplePattern, sample_pattern, SamplePattern::Independent, training) /* sample_sequence.h */             \
    X(float, filter_width, 1.f, training) /* pixels; Box ignores it (Python: 1.5 for B-H) */                   \
    X(bool, transparent_background, false, training) /* background contributes nothing; alpha = coverage */    \
    X(uint64_t, record_rays, 0, run) /* benchmark hook: keep the first N rays the tracer casts */              \
    /* Passes that record nothing on a path's way back (all in none and classic, after training in the */      \
    /* learned modes) go breadth first, rays in packets (PathTracer::trace_batch); false: depth first.  */     \
    X(bool, batched, true, window)                                                                             \
    X(uint32_t, data_passes, 0, run) /* bits of DataPass (data_passes.h): stored beside the image */           \
    /* The mist pass, as the world's Mist Pass settings define it (Blender's defaults): distance from the */   \
    /* camera where it starts, distance over which it rises to 1, falloff exponent (Quadratic 2, Linear  */    \
    /* 1, Inverse Quadratic 0.5).                                                                         */   \
    X(float, mist_start, 5.f, run)                                                                             \
    X(float, mist_depth, 25.f, run)                                                                            \
    X(float, mist_falloff, 2.f, run)                                                                           \
    X(double, time_limit, 0.0, training) /* seconds; 0 = none; reaching it stops like cancel */                \
    /* Largest pass (samples per pixel added to the whole image at once; passes grow 1, 1, 2, 4, ... up  */    \
    /* to it). Between passes the image is complete; the viewport uses 1 so it refines evenly.          */     \
    X(uint32_t, max_pass_samples, 16, training)                                                                \
    /* Adaptive sampling (Cycles' Noise Threshold): after adaptive_min_samples (0: automatic) a pixel    */    \
    /* whose noise estimate (adaptive_sampling.h) is below the threshold stops receiving samples; 0: off. */   \
    X(float, adaptive_threshold, 0.f, window) /* (adaptive sampling starts after training) */                  \
    X(uint32_t, adaptive_min_samples, 0, window)                                                               \
    /* ---- ADRRS and EARS (roulette = adrrs | ears; the window only in adrrs) ---- */                         \
    X(float, window_width, 5.f, window) /* s: the window spans [2I/(1+s), 2sI/(1+s)] */                        \
    X(uint32_t, cache_resolution, 16, training) /* cache cells along the longest axis of the bounds */         \
    X(uint32_t, cache_directions, 0, training) /* directional bins (K*K); 0 = auto (1: diffuse only, ears) */  \
    X(uint32_t, cache_min_samples, 16, training) /* samples before a cache entry may be used */                \
    X(float, cache_max_megabytes, 256.f, training) /* memory cap (finer levels stop growing beyond it) */      \
    X(float, cache_max_relative_error, 0.3f, training) /* relative standard error above which not used */      \
    X(float, training_fraction, 0.15f, training) /* share of samples spent training (they stay in image) */    \
    X(float, min_survival, 0.f, window) /* roulette keeps a path at least this likely; 0: survival_floor() */  \
    X(float, max_split, 8.f, window) /* split cap per vertex (8 beat 20 in bench adrrs) */                     \
    X(uint32_t, max_tree_copies, 1000, window) /* extra copies per camera sample; then no splitting */         \
    X(uint32_t, pixel_estimate_radius, 1, training) /* box filter radius (pixels) of the pixel estimate I */   \
    X(float, pixel_estimate_floor, 0.05f, training) /* I + floor * image mean: no endless splits on black */   \
    /* After training, I is rebuilt from the whole image so far each time its samples per pixel have  */       \
    /* grown by this factor since I was last built (0: I stays the training passes' own).             */       \
    X(float, pixel_estimate_refresh, 2.f, window)                                                              \
    /* Training ends after its first pass when less than this share of the light that pass found came  */      \
    /* after more than one bounce: with direct light dominating, the decisions have little to win.     */      \
    X(float, min_indirect_share, 0.05f, training)                                                              \
    X(CachePoison, cache_poison, CachePoison::None, training) /* test hook: corrupt the trained cache */       \
    X(float, cache_poison_scale, 100.f, training)                                                              \
    /* ---- Path guiding (any roulette mode; guiding_field.h) ---- */                                          \
    X(bool, guiding, false, training) /* learn where light comes from in the training passes, sample it */     \
    X(float, guiding_fraction, 0.5f, training) /* share drawn from the guide until a region learned its own */ \
    X(float, guiding_learn_fraction, 0.5f, training) /* share of samples (and time) the guide learns in */     \
    X(bool, guiding_poison, false, training) /* test hook: guide towards the opposite of what was learned */   \
    /* ADRRS's adjoint at a vertex also takes the guide's incident radiance estimate at the previous     */    \
    /* vertex along the ray (the larger of it and the cache's, as Vorba & Krivanek 2016 do). Off: on the */    \
    /* two rooms it decided 70% of the windows and split more for less (README, "Path guiding").         */    \
    X(bool, guiding_adjoint, false, window)

// Whether a setting's role makes a trained cache stale when it changes.
#define ADRRS_SETTING_TRAINS_training true
#define ADRRS_SETTING_TRAINS_window false
#define ADRRS_SETTING_TRAINS_run false

struct RenderSettings {
#define ADRRS_DECLARE_SETTING(type, field, initial, role) type field = initial;
    ADRRS_RENDER_SETTINGS(ADRRS_DECLARE_SETTING)
#undef ADRRS_DECLARE_SETTING

    // Whether a cache trained under `o` is what training under these settings would build.
    bool same_training(const RenderSettings& o) const {
        bool same = true;
#define ADRRS_COMPARE_SETTING(type, field, initial, role) \
    same = same && (!ADRRS_SETTING_TRAINS_##role || field == o.field);
        ADRRS_RENDER_SETTINGS(ADRRS_COMPARE_SETTING)
#undef ADRRS_COMPARE_SETTING
        return same;
    }

    // The survival probability the learned decisions never go below: min_survival, or with 0 the mode's
    // own. ADRRS's window aims each survivor at the pixel value and needs deep roulette where the cache
    // sees little light (two rooms, 10 s: floor 0.05 efficiency 0.97, 0.25 gave 0.52). EARS's factor
    // trusts the second moments it learned, which heavy-tailed light (caustics through the glossy box's
    // glass) underestimates in most cells: a floor of 0.25 bounds what a survivor carries to 4x, and at
    // 0.25 instead of 0.05 EARS went 3.1 -> 4.6 on the glossy box, 0.77 -> 1.04 on the two rooms, 89 ->
    // 91 on the Cornell box (bench_common scenes, 10 s, 2-3 seeds; docs/DESIGN.md, "EARS").
    static constexpr float kAdrrsSurvivalFloor = 0.05f, kEarsSurvivalFloor = 0.25f;
    float survival_floor() const {
        if (min_survival > 0.f) return min_survival;
        return roulette == RouletteMode::Ears ? kEarsSurvivalFloor : kAdrrsSurvivalFloor;
    }

    uint32_t training_samples() const {
        if (!trains_cache(roulette) && !guiding) return 0;
        const double t = std::round(double(training_fraction) * samples);
        return uint32_t(std::min<double>(samples, std::max(1.0, t)));
    }

    void validate() const {
        auto fail = [](const std::string& what) { throw std::invalid_argument("settings: " + what); };
        if (samples == 0) fail("samples must be at least 1");
        if (samples > (1u << 24)) fail("samples above 16777216");
        if (sample_offset > (uint64_t(1) << 40)) fail("sample_offset above 2^40");
        if (max_depth > 1024) fail("max_depth above 1024");
        if (max_pass_samples < 1 || max_pass_samples > 4096) fail("max_pass_samples must be in [1, 4096]");
        if (threads > 1024) fail("threads above 1024");
        if (record_rays > (uint64_t(1) << 28)) fail("record_rays above 2^28");
        if (data_passes & ~kAllDataPasses) fail("data_passes has unknown bits");
        if (!std::isfinite(mist_start)) fail("mist_start must be finite");
        if (!(mist_depth >= 0.f && mist_depth < kInfinity)) fail("mist_depth must be finite and >= 0");
        if (!(mist_falloff > 0.f && mist_falloff <= 16.f)) fail("mist_falloff must be in (0, 16]");
        if (!(adaptive_threshold >= 0.f && adaptive_threshold <= 1.f)) fail("adaptive_threshold must be in [0, 1]");
        if (adaptive_min_samples > (1u << 24)) fail("adaptive_min_samples above 16777216");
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
        if (!(min_survival >= 0.f && min_survival <= 1.f)) fail("min_survival must be in [0, 1] (0: automatic)");
        if (!(max_split >= 1.f && max_split <= 1000.f)) fail("max_split must be in [1, 1000]");
        if (max_tree_copies > 1000000) fail("max_tree_copies above 1000000");
        if (pixel_estimate_radius > 16) fail("pixel_estimate_radius above 16");
        if (!(pixel_estimate_floor >= 0.f && pixel_estimate_floor <= 100.f))
            fail("pixel_estimate_floor must be in [0, 100]");
        if (!(pixel_estimate_refresh == 0.f || (pixel_estimate_refresh >= 1.f && pixel_estimate_refresh <= 1e6f)))
            fail("pixel_estimate_refresh must be 0 (never) or in [1, 1e6]");
        if (!(cache_poison_scale >= 0.f)) fail("cache_poison_scale must be >= 0");
        if (!(min_indirect_share >= 0.f && min_indirect_share <= 1.f)) fail("min_indirect_share must be in [0, 1]");
        if (!(guiding_fraction > 0.f && guiding_fraction < 1.f)) fail("guiding_fraction must be in (0, 1)");
        if (!(guiding_learn_fraction > 0.f && guiding_learn_fraction <= 1.f))
            fail("guiding_learn_fraction must be in (0, 1]");
    }
};

}  // namespace adrrs
