#include "radiance_cache.h"

#include <stdexcept>

namespace adrrs {

namespace {
// Packed key: x, y, z cell (16 bits each: resolution <= 65536; the extra cell a grid keeps for points
// on its upper faces is merged into the last one at the top resolution), orientation (3 bits),
// directional bin (13 bits: at most 1024 bins plus the diffuse vertices' shared one).
constexpr int kAxisBits = 16;
constexpr uint32_t kAxisCells = 1u << kAxisBits;
constexpr uint64_t kAxisMask = kAxisCells - 1;
constexpr int kOrientationShift = 3 * kAxisBits;
constexpr int kDirectionShift = kOrientationShift + 3;
constexpr uint64_t kEmptyKey = ~uint64_t(0);  // orientation bits 111 never occur (6 orientations)

inline uint64_t hash_key(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
}  // namespace

RadianceCache::RadianceCache(const Bounds& b, const CacheSettings& settings)
    : settings_(settings), direction_res_(uint32_t(std::lround(std::sqrt(double(settings.directional_bins))))) {
    if (settings.resolution < 1 || settings.resolution > 65536)
        throw std::invalid_argument("settings: cache_resolution must be in [1, 65536]");
    if (settings.directional_bins < 1 || settings.directional_bins > 1024 ||
        direction_res_ * direction_res_ != settings.directional_bins)
        throw std::invalid_argument("settings: directional_bins must be a square K*K in [1, 1024]");
    Bounds bounds = b;
    if (bounds.empty()) bounds.extend({0.f, 0.f, 0.f});
    const Vec3 extent = bounds.hi - bounds.lo;
    const float longest = std::max({extent.x, extent.y, extent.z});
    origin_ = bounds.lo;
    for (uint32_t res = settings.resolution;; res = std::max(1u, res / 4)) {
        Level level;
        level.resolution = res;
        const float cell = longest > 0.f ? longest / float(res) : 1.f;
        level.inv_cell_size = 1.f / cell;
        for (int a = 0; a < 3; ++a)  // +1: points on the upper faces fall inside the last cell
            level.dims[a] =
                std::max<uint32_t>(1, std::min<uint32_t>(uint32_t(std::ceil(extent[a] / cell)) + 1, kAxisCells));
        levels_.push_back(std::move(level));
        if (res == 1) break;
    }
}

CachePoint RadianceCache::point(Vec3 p, Vec3 ng, Vec3 towards_previous, bool directional) const {
    CachePoint q;
    q.p = p;
    const float ax = std::fabs(ng.x), ay = std::fabs(ng.y), az = std::fabs(ng.z);
    const int axis = (ax >= ay && ax >= az) ? 0 : (ay >= az ? 1 : 2);
    q.orientation = uint32_t(axis * 2 + (ng[axis] < 0.f ? 1 : 0));
    const uint32_t res = direction_res_;
    if (res == 1) return q;
    if (!directional) {
        q.direction = res * res;  // the cell's shared bin
        return q;
    }
    // Octahedral map of the unit direction to [-1,1]^2, then a K x K grid.
    const Vec3 d = towards_previous;
    const float l1 = std::fabs(d.x) + std::fabs(d.y) + std::fabs(d.z);
    float u = l1 > 0.f ? d.x / l1 : 0.f, v = l1 > 0.f ? d.y / l1 : 0.f;
    if (d.z < 0.f) {
        const float uu = (1.f - std::fabs(v)) * std::copysign(1.f, u);
        const float vv = (1.f - std::fabs(u)) * std::copysign(1.f, v);
        u = uu;
        v = vv;
    }
    const uint32_t iu = std::min(res - 1, uint32_t(std::max(0.f, (u * 0.5f + 0.5f) * float(res))));
    const uint32_t iv = std::min(res - 1, uint32_t(std::max(0.f, (v * 0.5f + 0.5f) * float(res))));
    q.direction = iv * res + iu;
    return q;
}

uint64_t RadianceCache::key(const Level& level, const CachePoint& q) const {
    uint64_t k = 0;
    for (int a = 0; a < 3; ++a) {
        const float f = (q.p[a] - origin_[a]) * level.inv_cell_size;
        const uint32_t i = f > 0.f ? std::min<uint32_t>(uint32_t(f), level.dims[a] - 1) : 0u;  // NaN -> 0
        k |= uint64_t(i) << (kAxisBits * a);
    }
    return k | (uint64_t(q.orientation) << kOrientationShift) | (uint64_t(q.direction) << kDirectionShift);
}

void RadianceCache::add(const std::vector<CacheRecord>& records) {
    size_t cells_now = cells();
    for (Level& level : levels_) {
        const bool coarsest = &level == &levels_.back();  // tiny, always kept: queries always find an answer
        for (const CacheRecord& r : records) {
            const uint64_t k = key(level, r.point);
            auto it = level.index.find(k);
            if (it == level.index.end()) {
                if (!coarsest && (cells_now + 1) * kBytesPerCell > settings_.max_bytes) {
                    ++dropped_;
                    continue;
                }
                it = level.index.emplace(k, uint32_t(level.entries.size())).first;
                level.entries.emplace_back();
                ++cells_now;
            }
            Entry& e = level.entries[it->second];
            const double y = double(r.value.mean());
            for (int c = 0; c < 3; ++c) {
                e.sum[c] += r.value[c];
                e.sum_sq[c] += r.value[c] * r.value[c];
            }
            e.sum_cost += r.cost;
            e.sum_y += y;
            e.sum_yy += y * y;
            ++e.count;
        }
    }
}

void RadianceCache::freeze() {
    for (Level& level : levels_) {
        // Each entry's own estimate first; the resolution below replaces what is not reliable.
        level.resolved.resize(level.entries.size());
        for (size_t i = 0; i < level.entries.size(); ++i) {
            const Entry& e = level.entries[i];
            Estimate& f = level.resolved[i];
            const double n = double(e.count);
            f.mean = Color(float(e.sum[0] / n), float(e.sum[1] / n), float(e.sum[2] / n));
            f.level = uint8_t(&level - levels_.data());
            f.efficiency = efficiency(e, f.level);
            const double mean_y = e.sum_y / n;
            f.reliable = false;
            if (e.count >= std::max<uint32_t>(2, settings_.min_samples) && mean_y > 0.0) {
                const double var = std::max(0.0, (e.sum_yy - n * mean_y * mean_y) / (n - 1.0));
                const double rel_err = std::sqrt(var / n) / mean_y;
                f.reliable = std::isfinite(rel_err) && rel_err <= settings_.max_relative_error && f.mean.is_finite();
            }
            // EARS's second moment is no more trustworthy than the mean of the same samples: a cell whose
            // mean is still uncertain (a few rare bright paths among many dark ones) underestimates its
            // second moment more often than not, and EARS would roulette there. It defers to a coarser
            // level that pooled more (10 s, floor 0.25: glossy box 4.6 -> 5.8 efficiency, Cornell box 91
            // -> 97, two rooms 1.04 -> 0.95, within its seeds' spread).
            f.efficiency.reliable = f.efficiency.reliable && f.reliable;
        }
    }
    // Kept, not recounted: progress displays ask for it several times a second, under the session's lock.
    const Level& finest = levels_.front();
    size_t reliable = 0;
    // Reliable for what the records train: EARS records measure a cost, ADRRS records do not.
    bool costs = false;
    for (const Entry& e : finest.entries) costs = costs || e.sum_cost > 0.f;
    for (const Estimate& f : finest.resolved) reliable += costs ? f.efficiency.reliable : f.reliable;
    reliable_share_ = finest.resolved.empty() ? 0.0 : double(reliable) / double(finest.resolved.size());
    for (Level& level : levels_) {
        size_t capacity = 16;
        while (capacity < 2 * level.index.size()) capacity *= 2;
        level.slots.assign(capacity, Slot{kEmptyKey, Color(0.f), 0, false, 0});
        level.slot_mask = capacity - 1;
        for (const auto& [k, i] : level.index) {
            uint64_t slot = hash_key(k) & level.slot_mask;
            while (level.slots[slot].key != kEmptyKey) slot = (slot + 1) & level.slot_mask;
            level.slots[slot].key = k;
            level.slots[slot].entry = i;
        }
    }
    // Resolve each entry to the finest reliable level at or above it, coarsest first.
    for (size_t l = levels_.size(); l-- > 0;) {
        Level& level = levels_[l];
        if (l + 1 == levels_.size()) continue;
        const Level& parent = levels_[l + 1];
        for (const auto& [k, i] : level.index) {
            Estimate& out = level.resolved[i];  // the entry's own estimate until here
            if (out.reliable && out.efficiency.reliable) continue;
            // Any point of the cell maps to the same parent cell (parent cells are 4x larger, aligned).
            CachePoint q;
            for (int a = 0; a < 3; ++a)
                q.p[a] = origin_[a] + (float((k >> (kAxisBits * a)) & kAxisMask) + 0.5f) / level.inv_cell_size;
            q.orientation = uint32_t((k >> kOrientationShift) & 7u);
            q.direction = uint32_t(k >> kDirectionShift);
            const Slot* p = find(parent, key(parent, q));
            if (!p) continue;
            // Each part (ADRRS's mean, EARS's efficiency) from the finest level where it is reliable.
            const Estimate& above = parent.resolved[p->entry];
            const Efficiency own_efficiency = out.efficiency;
            if (!out.reliable) out = above;
            out.efficiency = own_efficiency.reliable ? own_efficiency : above.efficiency;
        }
    }
    fill_slots();
}

void RadianceCache::fill_slots() {
    for (Level& level : levels_)
        for (Slot& slot : level.slots) {
            if (slot.key == kEmptyKey) continue;
            const Estimate& e = level.resolved[slot.entry];
            slot.mean = e.mean;
            slot.reliable = e.reliable;
            slot.level = e.level;
        }
}

RadianceCache::Efficiency RadianceCache::efficiency(const Entry& e, uint8_t level) const {
    Efficiency f;
    f.level = level;
    const double n = double(e.count);
    const double cost = double(e.sum_cost) / n;
    if (e.count < std::max<uint32_t>(2, settings_.min_samples) || !(cost > 0.0)) return f;
    bool any_light = false;
    for (int c = 0; c < 3; ++c) {
        const double moment = double(e.sum_sq[c]) / n, mean = double(e.sum[c]) / n;
        f.moment_per_cost[c] = float(moment / cost);
        f.variance_per_cost[c] = float(std::max(0.0, moment - mean * mean) / cost);
        any_light = any_light || moment > 0.0;
    }
    f.reliable = any_light && f.moment_per_cost.is_finite() && f.variance_per_cost.is_finite();
    return f;
}

const RadianceCache::Slot* RadianceCache::find(const Level& level, uint64_t k) {
    if (level.slots.empty()) return nullptr;
    for (uint64_t i = hash_key(k) & level.slot_mask;; i = (i + 1) & level.slot_mask) {
        const Slot& slot = level.slots[i];
        if (slot.key == k) return &slot;
        if (slot.key == kEmptyKey) return nullptr;
    }
}

RadianceCache::Estimate RadianceCache::lookup(const CachePoint& q) const {
    for (const Level& level : levels_)
        if (const Slot* slot = find(level, key(level, q))) return level.resolved[slot->entry];  // finest reliable
    return {};
}

RadianceCache::Estimate RadianceCache::lookup_mean(const CachePoint& q) const {
    Estimate e;
    for (const Level& level : levels_)
        if (const Slot* slot = find(level, key(level, q))) {
            e.mean = slot->mean;
            e.reliable = slot->reliable;
            e.level = slot->level;
            break;
        }
    return e;
}

void RadianceCache::poison(CachePoison mode, float scale) {
    for (Level& level : levels_)
        for (Estimate& f : level.resolved) {
            switch (mode) {
                case CachePoison::None:
                    break;
                case CachePoison::Zero:
                    f.mean = f.efficiency.moment_per_cost = f.efficiency.variance_per_cost = Color(0.f);
                    break;
                case CachePoison::Scale:
                    f.mean = f.mean * scale;
                    f.efficiency.moment_per_cost = f.efficiency.moment_per_cost * (scale * scale);
                    f.efficiency.variance_per_cost = f.efficiency.variance_per_cost * (scale * scale);
                    break;
                case CachePoison::NaN:
                    f.mean = f.efficiency.moment_per_cost = f.efficiency.variance_per_cost = Color(std::nanf(""));
                    break;
                case CachePoison::Inf:
                    f.mean = f.efficiency.moment_per_cost = f.efficiency.variance_per_cost = Color(kInfinity);
                    break;
            }
        }
    fill_slots();
}

size_t RadianceCache::cells() const {
    size_t n = 0;
    for (const Level& level : levels_) n += level.entries.size();
    return n;
}

size_t RadianceCache::bytes() const {
    // Entries and lookup tables, plus the hash maps' buckets and nodes (key, value, next pointer).
    const size_t node = sizeof(uint64_t) + sizeof(uint32_t) + sizeof(void*) + 4;
    size_t b = 0;
    for (const Level& level : levels_)
        b += level.entries.size() * sizeof(Entry) + level.resolved.size() * sizeof(Estimate) +
             level.index.bucket_count() * sizeof(void*) + level.index.size() * node + level.slots.size() * sizeof(Slot);
    return b;
}

}  // namespace adrrs
