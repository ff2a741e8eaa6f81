// Per-render settings: one definition of every knob, with the defaults users get.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "film.h"

namespace adrrs {

enum class RouletteMode : uint8_t {
    None,     // paths end only at max_depth (or when nothing is reflected)
    Classic,  // survival probability min(1, max channel of the path weight) from rr_min_depth on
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

    void validate() const {
        auto fail = [](const std::string& what) { throw std::invalid_argument("settings: " + what); };
        if (samples == 0) fail("samples must be at least 1");
        if (samples > (1u << 24)) fail("samples above 16777216");
        if (max_depth > 1024) fail("max_depth above 1024");
        if (threads > 1024) fail("threads above 1024");
        if (record_rays > (uint64_t(1) << 28)) fail("record_rays above 2^28");
        if (!(filter_width > 0.f && filter_width <= 16.f)) fail("filter_width must be in (0, 16] pixels");
    }
};

}  // namespace adrrs
