// The ADRRS weight window (Vorba & Krivanek 2016, sec. 4; docs/DESIGN.md).
//
// A path at vertex y carries the expected contribution e = mean(nu (*) L_r(y, w)): its weight times the
// radiance the cache predicts its continuation brings back, reduced to one number as the mean over RGB.
// The pixel it belongs to is expected to be I. With window width s the contribution is kept within
//     [2I/(1+s), 2sI/(1+s)]   (centred on I, upper/lower bound ratio s):
// below it the path is rouletted with survival probability q = e(1+s)/(2I), so a survivor's expected
// contribution is the lower bound; above it the path is split into q = e(1+s)/(2sI) copies (stochastic
// rounding: floor(q + xi) copies, each with weight nu/q); inside it passes. Any q > 0 with weight nu/q keeps
// the estimator unbiased, so the caps below (minimum survival, maximum split factor) only trade variance
// for work, never the expected value.
#pragma once

#include <algorithm>
#include <cmath>

namespace adrrs {

struct WindowDecision {
    enum class Kind { Pass, Roulette, Split };
    Kind kind = Kind::Pass;
    float factor = 1.f;  // q: survival probability (< 1) or split factor (> 1); survivors carry nu / q
    bool capped = false;  // q was clamped to min_survival or max_split
};

struct WeightWindow {
    float width = 5.f;  // s > 1
    float min_survival = 0.05f;
    float max_split = 8.f;

    // expected: e = mean(nu (*) L_r) > 0; pixel: I > 0. Both finite (callers fall back otherwise).
    WindowDecision decide(float expected, float pixel) const {
        WindowDecision d;
        const float lower = 2.f * pixel / (1.f + width);
        const float upper = width * lower;
        if (expected < lower) {
            d.kind = WindowDecision::Kind::Roulette;
            d.factor = expected / lower;
            if (d.factor < min_survival) {
                d.factor = min_survival;
                d.capped = true;
            }
        } else if (expected > upper) {
            d.kind = WindowDecision::Kind::Split;
            d.factor = expected / upper;
            if (d.factor > max_split) {
                d.factor = max_split;
                d.capped = true;
            }
        }
        return d;
    }
};

}  // namespace adrrs
