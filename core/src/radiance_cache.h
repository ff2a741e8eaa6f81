// Radiance cache: what the ADRRS decisions ask "how much light will this path's continuation bring back?"
//
// Spatial part: a hashed uniform grid over the scene bounds whose cells are (longest bounds axis /
// resolution) wide, so memory follows the surfaces paths actually visit, not the bounding volume. Each
// cell is further split by the orientation of the surface normal (its dominant axis and sign), which keeps
// the two sides of a thin wall apart, and optionally by the direction towards the previous vertex
// (octahedral bins) for non-diffuse surfaces; a diffuse-only scene uses one directional bin.
//
// What is learned: L_r(y, w), the radiance the path's continuation from y brought back towards the
// previous vertex, measured after y's own emission and next-event estimate were added (so it is exactly
// the quantity a decision at y is about). Zero-valued samples are recorded too: leaving them out would
// bias the mean high. An entry keeps count, the RGB mean, and the variance of the RGB mean; it is used only
// when reliable (enough samples and a small relative standard error); otherwise the caller falls back.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "math.h"

namespace adrrs {

struct Bounds {
    Vec3 lo{kInfinity, kInfinity, kInfinity}, hi{-kInfinity, -kInfinity, -kInfinity};
    void extend(Vec3 p) {
        lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
        hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    }
    bool empty() const { return !(lo.x <= hi.x); }
};

struct CacheKey {
    uint64_t cell = 0;  // grid x, y, z (20 bits each) and normal orientation (3 bits)
    uint32_t direction = 0;
    bool operator==(const CacheKey& o) const { return cell == o.cell && direction == o.direction; }
};

struct CacheKeyHash {
    size_t operator()(const CacheKey& k) const {
        uint64_t z = k.cell ^ (uint64_t(k.direction) * 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return size_t(z ^ (z >> 31));
    }
};

struct CacheRecord {
    CacheKey key;
    Color value;
};

struct CacheSettings {
    uint32_t resolution = 32;         // cells along the longest axis of the scene bounds
    uint32_t directional_bins = 1;    // 1, or K*K octahedral bins of the outgoing direction
    uint32_t min_samples = 16;        // an entry needs this many samples...
    float max_relative_error = 0.3f;  // ...and a relative standard error of its mean at most this
};

enum class CachePoison : uint8_t { None, Zero, Scale, NaN, Inf };

class RadianceCache {
public:
    RadianceCache(const Bounds& scene_bounds, const CacheSettings& settings);

    CacheKey key(Vec3 p, Vec3 ng, Vec3 towards_previous) const;

    // Adds training samples (single-threaded; the session merges per-tile buffers in tile order so the
    // result does not depend on the thread count).
    void add(const std::vector<CacheRecord>& records);
    // Recomputes the lookup table (means, reliability) from the accumulated sums.
    void freeze();
    // Test hook: overwrite every entry's value (reliability kept) to check the estimator stays unbiased.
    void poison(CachePoison mode, float scale);

    struct Estimate {
        Color mean;
        bool reliable = false;
    };
    // Thread-safe between freeze() calls. Missing cells come back unreliable.
    Estimate lookup(const CacheKey& key) const {
        const auto it = index_.find(key);
        if (it == index_.end()) return {};
        return frozen_[it->second];
    }

    size_t cells() const { return entries_.size(); }
    size_t bytes() const;
    double reliable_share() const;
    float cell_size() const { return cell_size_; }
    const CacheSettings& settings() const { return settings_; }

private:
    struct Entry {
        double sum_r = 0, sum_g = 0, sum_b = 0;  // of the RGB samples
        double sum_y = 0, sum_yy = 0;            // of the samples' RGB mean, for the variance
        uint64_t count = 0;
    };
    CacheSettings settings_;
    Vec3 origin_;
    float cell_size_ = 1.f, inv_cell_size_ = 1.f;
    uint32_t dims_[3] = {1, 1, 1};
    std::unordered_map<CacheKey, uint32_t, CacheKeyHash> index_;
    std::vector<Entry> entries_;
    std::vector<Estimate> frozen_;
};

}  // namespace adrrs
