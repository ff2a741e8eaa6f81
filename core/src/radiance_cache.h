// Radiance cache: what the ADRRS decisions ask "how much light will this path's continuation bring back?"
//
// Spatial part: a hashed uniform grid over the scene bounds whose cells are (longest bounds axis /
// resolution) wide, so memory follows the surfaces paths actually visit, not the bounding volume. Each
// cell is further split by the orientation of the surface normal (its dominant axis and sign), which keeps
// the two sides of a thin wall apart, and optionally by the direction towards the previous vertex
// (K x K octahedral bins). Only vertices whose reflection depends on where they are seen from (a
// non-diffuse material) are binned by direction; diffuse ones share one extra bin per cell, K*K, which
// learns from all their records instead of 1/K^2 of them. A diffuse-only scene uses one bin (K = 1).
//
// What is learned: L_r(y, w), the radiance the path's continuation from y brought back towards the
// previous vertex, measured after y's own emission and next-event estimate were added (so it is exactly
// the quantity a decision at y is about). Zero-valued samples are recorded too: leaving them out would
// bias the mean high. An entry keeps count, the RGB mean, and the variance of the RGB mean; it is used only
// when reliable (enough samples and a small relative standard error). Every sample also trains coarser
// levels (see RadianceCache), so an unreliable fine cell can defer to a reliable coarse one; only when no
// level is reliable does the caller fall back to classic roulette.
//
// EARS records (efficiency_aware.h) carry a cost too, the rays one continuation copy cast: an entry then
// also knows the per-channel second moment and variance of one copy's contribution per unit of cost,
// which is what the efficiency-optimal splitting factor is made of.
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

// Where a cache sample or query is: position, normal orientation bucket, directional bin.
struct CachePoint {
    Vec3 p;
    uint32_t orientation = 0;  // dominant axis of the geometric normal (0..2) * 2 + sign
    uint32_t direction = 0;  // octahedral bin of the direction towards the previous vertex (K*K: any)
};

struct CacheRecord {
    CachePoint point;
    Color value;
    float cost = 0.f;  // rays the recorded continuation cast (EARS records; 0: not measured)
};

struct CacheSettings {
    uint32_t resolution = 32;  // cells along the longest axis of the scene bounds (finest level)
    uint32_t directional_bins = 1;  // 1, or K*K octahedral bins of the outgoing direction
    uint32_t min_samples = 16;  // an entry needs this many samples...
    float max_relative_error = 0.3f;  // ...and a relative standard error of its mean at most this
    size_t max_bytes = size_t(256) << 20;  // beyond it the finer levels stop adding cells
};

enum class CachePoison : uint8_t { None, Zero, Scale, NaN, Inf };

// Levels: the finest grid has `resolution` cells along the longest axis; each coarser level has 4x
// fewer per axis, down to a single cell. Every sample trains every level. A query uses the finest level
// whose entry is reliable, so sparsely visited regions still get a (coarser) adjoint estimate instead of
// no decision at all; only when no level is reliable does the caller fall back.
class RadianceCache {
public:
    RadianceCache(const Bounds& scene_bounds, const CacheSettings& settings);

    // directional: the surface's reflection depends on the outgoing direction (false: the shared bin).
    CachePoint point(Vec3 p, Vec3 ng, Vec3 towards_previous, bool directional) const;

    // Adds training samples (single-threaded per level; the session merges per-tile buffers in tile
    // order so the result does not depend on the thread count).
    void add(const std::vector<CacheRecord>& records);
    // Recomputes the lookup tables (means, reliability, finest reliable level) from the sums.
    void freeze();
    // Test hook: overwrite every entry's value (reliability kept) to check the estimator stays unbiased.
    void poison(CachePoison mode, float scale);

    // Per unit of cost (rays), of one continuation copy's contribution: E[X^2] / E[cost] and
    // Var[X] / E[cost], per channel. Reliable with enough samples, a measured cost and any light.
    struct Efficiency {
        Color moment_per_cost, variance_per_cost;
        bool reliable = false;
        uint8_t level = 0;
    };
    struct Estimate {
        Color mean;
        bool reliable = false;
        uint8_t level = 0;  // which level answered (0 = finest)
        Efficiency efficiency;  // resolved on its own: the finest level where it is reliable
    };
    // Thread-safe between freeze() calls. Unreliable when no level has a reliable entry.
    Estimate lookup(const CachePoint& q) const;
    // The same answer without the efficiency part (left unreliable), for ADRRS: it touches one cache
    // line per level instead of two.
    Estimate lookup_mean(const CachePoint& q) const;

    size_t levels() const { return levels_.size(); }
    size_t cells() const;  // entries over all levels
    size_t cells_dropped() const { return dropped_; }  // cells not created because of max_bytes
    size_t bytes() const;
    // Of the finest level's entries, at freeze(): reliable for ADRRS (no costs recorded) or EARS.
    double reliable_share() const { return reliable_share_; }

private:
    struct Entry {
        double sum_y = 0, sum_yy = 0;  // of the samples' RGB mean: the mean and its variance
        // Per channel, of the samples and their squares (EARS), and the samples' cost: floats, as the cache's
        // memory is mostly entries (their means and ratios need no more than float precision).
        float sum[3] = {0, 0, 0}, sum_sq[3] = {0, 0, 0};
        float sum_cost = 0;
        uint32_t count = 0;
    };
    // An open-addressing slot: the key next to what an ADRRS decision reads. Keys, entry indices and
    // estimates in three arrays cost three cache misses per lookup, 8.7% of an ADRRS render of the
    // glossy box; here the slot is one half of a cache line.
    struct alignas(32) Slot {
        uint64_t key;
        Color mean;
        uint32_t entry;  // into entries / resolved (EARS's efficiency)
        bool reliable;
        uint8_t level;
    };
    static constexpr size_t kBytesPerCell = sizeof(Entry) + sizeof(Estimate) + 48 /* hash node, bucket */ +
                                            2 * sizeof(Slot) /* open-addressing slots, at most half full */;
    struct Level {
        uint32_t resolution = 1;
        float inv_cell_size = 1.f;
        uint32_t dims[3] = {1, 1, 1};
        std::unordered_map<uint64_t, uint32_t> index;  // packed key -> entry (training)
        // The same map as an open-addressing table (linear probing) of resolved estimates, rebuilt by
        // freeze(): lookups sit on the hot path of every decision.
        std::vector<Slot> slots;
        uint64_t slot_mask = 0;
        std::vector<Entry> entries;
        std::vector<Estimate> resolved;  // finest reliable estimate at or above this entry
    };
    uint64_t key(const Level& level, const CachePoint& q) const;
    Efficiency efficiency(const Entry& e, uint8_t level) const;
    static const Slot* find(const Level& level, uint64_t key);
    void fill_slots();  // the slots' copies of the resolved estimates

    CacheSettings settings_;
    uint32_t direction_res_;  // K of the K x K directional bins (point() runs at every decision)
    Vec3 origin_;
    std::vector<Level> levels_;
    size_t dropped_ = 0;
    double reliable_share_ = 0.0;
};

}  // namespace adrrs
