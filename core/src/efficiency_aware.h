// EARS: efficiency-aware Russian roulette and splitting (Rath, Grittmann, Herholz, Weier, Slusallek 2022;
// docs/DESIGN.md, "EARS").
//
// A vertex's continuation adds nu (*) X to the pixel, X one copy's contribution (BSDF weight times what
// the ray brings back) and nu the path weight. Making q copies on average (q < 1: roulette) adds about
// nu^2 M / q to the pixel's variance (M = E[X^2]) and q C_x to its cost (C_x = E[rays one copy casts]).
// The pixel's efficiency 1 / (variance x cost) is then largest at
//     q = (nu / I) sqrt(M / C_x) sqrt(C / V),
// in relative terms: I the pixel estimate, V the image's relative variance per camera sample and C its
// cost per sample (image_statistics.h). Per channel, q = sqrt(mean_c(nu_c^2 M_c / C_x)) / I * sqrt(C/V).
// Splitting only reduces the variance of the copies, not of what the path already carries, so where
// the second moment asks to split the variance Var[X] must agree: q from M when it rouletts, from Var[X]
// when both split, and 1 when they disagree (as the EARS authors do). Any q > 0 with weight nu / q keeps
// the estimator unbiased; min_survival and max_split bound it.
#pragma once

#include <cmath>

#include "radiance_cache.h"
#include "weight_window.h"

namespace adrrs {

// The pixel value a relative error is measured against: sqrt(I^2 + epsilon), as relMSE's
// (x - ref)^2 / (ref^2 + epsilon) does with the epsilon 0.01 the benchmarks and the EARS authors use
// (adrrs_core.metrics.rel_mse). With I alone, near-black pixels asked for endless splitting that this
// error measure does not reward: on the two rooms, whose dark room is most of the frame, EARS's
// efficiency was 1.44 then and 2.19 with this scale (10 s renders, 2 seeds).
constexpr float kRelativeErrorEpsilon = 0.01f;
inline float relative_error_scale(float pixel) { return std::sqrt(pixel * pixel + kRelativeErrorEpsilon); }

struct EfficiencyAwareRule {
    float min_survival = 0.05f;
    float max_split = 8.f;

    // nu: path weight; pixel: I > 0; image_factor: sqrt(C / V) > 0. A factor that is not finite and
    // positive comes back as NaN (callers fall back): a second moment of zero says the cell never saw
    // light come back, no evidence to roulette by (training marks such cells unreliable too).
    WindowDecision decide(Color nu, float pixel, const RadianceCache::Efficiency& e, float image_factor) const {
        auto optimal = [&](Color per_cost) {
            return std::sqrt(double((nu * nu * per_cost).mean())) / double(pixel) * double(image_factor);
        };
        const double from_moment = optimal(e.moment_per_cost), from_variance = optimal(e.variance_per_cost);
        WindowDecision d;
        if (!std::isfinite(from_moment) || !std::isfinite(from_variance) || !(from_moment > 0.0) ||
            !(from_variance >= 0.0)) {
            d.factor = std::nanf("");
            return d;
        }
        double q = from_moment;
        if (from_moment > 1.0) q = from_variance >= 1.0 ? from_variance : 1.0;
        if (q < min_survival) {
            q = min_survival;
            d.capped = true;
        } else if (q > max_split) {
            q = max_split;
            d.capped = true;
        }
        d.factor = float(q);
        d.kind = q < 1.0   ? WindowDecision::Kind::Roulette
                 : q > 1.0 ? WindowDecision::Kind::Split
                           : WindowDecision::Kind::Pass;
        return d;
    }
};

}  // namespace adrrs
