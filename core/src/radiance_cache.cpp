#include "radiance_cache.h"

#include <stdexcept>

namespace adrrs {

RadianceCache::RadianceCache(const Bounds& b, const CacheSettings& settings) : settings_(settings) {
    if (settings.resolution < 1 || settings.resolution > 65536)
        throw std::invalid_argument("settings: cache_resolution must be in [1, 65536]");
    Bounds bounds = b;
    if (bounds.empty()) bounds.extend({0.f, 0.f, 0.f});
    const Vec3 extent = bounds.hi - bounds.lo;
    const float longest = std::max({extent.x, extent.y, extent.z});
    // Pad so points on the upper faces fall inside the last cell; a flat scene still gets cubic cells.
    cell_size_ = longest > 0.f ? longest / float(settings.resolution) : 1.f;
    inv_cell_size_ = 1.f / cell_size_;
    origin_ = bounds.lo;
    for (int a = 0; a < 3; ++a)
        dims_[a] = std::max<uint32_t>(1, std::min<uint32_t>(uint32_t(std::ceil(extent[a] * inv_cell_size_)) + 1,
                                                            (1u << 20) - 1));
}

CacheKey RadianceCache::key(Vec3 p, Vec3 ng, Vec3 towards_previous) const {
    uint64_t cell = 0;
    for (int a = 0; a < 3; ++a) {
        const float f = (p[a] - origin_[a]) * inv_cell_size_;
        const uint32_t i = f > 0.f ? std::min<uint32_t>(uint32_t(f), dims_[a] - 1) : 0u;  // NaN -> 0
        cell |= uint64_t(i) << (20 * a);
    }
    // Normal orientation: dominant axis (0..2) and its sign.
    const float ax = std::fabs(ng.x), ay = std::fabs(ng.y), az = std::fabs(ng.z);
    const int axis = (ax >= ay && ax >= az) ? 0 : (ay >= az ? 1 : 2);
    const uint64_t side = ng[axis] < 0.f ? 1u : 0u;
    cell |= uint64_t(axis * 2 + side) << 60;

    CacheKey k;
    k.cell = cell;
    if (settings_.directional_bins > 1) {
        // Octahedral map of the unit direction to [0,1]^2, then a K x K grid.
        const uint32_t res = uint32_t(std::lround(std::sqrt(double(settings_.directional_bins))));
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
        k.direction = iv * res + iu;
    }
    return k;
}

void RadianceCache::add(const std::vector<CacheRecord>& records) {
    for (const CacheRecord& r : records) {
        auto [it, inserted] = index_.try_emplace(r.key, uint32_t(entries_.size()));
        if (inserted) entries_.emplace_back();
        Entry& e = entries_[it->second];
        const double y = double(r.value.mean());
        e.sum_r += r.value.r;
        e.sum_g += r.value.g;
        e.sum_b += r.value.b;
        e.sum_y += y;
        e.sum_yy += y * y;
        ++e.count;
    }
}

void RadianceCache::freeze() {
    frozen_.resize(entries_.size());
    for (size_t i = 0; i < entries_.size(); ++i) {
        const Entry& e = entries_[i];
        Estimate& f = frozen_[i];
        const double n = double(e.count);
        f.mean = Color(float(e.sum_r / n), float(e.sum_g / n), float(e.sum_b / n));
        const double mean_y = e.sum_y / n;
        f.reliable = false;
        if (e.count >= std::max<uint32_t>(2, settings_.min_samples) && mean_y > 0.0) {
            const double var = std::max(0.0, (e.sum_yy - n * mean_y * mean_y) / (n - 1.0));
            const double rel_err = std::sqrt(var / n) / mean_y;
            f.reliable = std::isfinite(rel_err) && rel_err <= settings_.max_relative_error && f.mean.is_finite();
        }
    }
}

void RadianceCache::poison(CachePoison mode, float scale) {
    for (Estimate& f : frozen_) {
        switch (mode) {
            case CachePoison::None: break;
            case CachePoison::Zero: f.mean = Color(0.f); break;
            case CachePoison::Scale: f.mean = f.mean * scale; break;
            case CachePoison::NaN: f.mean = Color(std::nanf("")); break;
            case CachePoison::Inf: f.mean = Color(kInfinity); break;
        }
    }
}

size_t RadianceCache::bytes() const {
    // Entries and lookup table, plus the hash map's buckets and nodes (key, value, next pointer, hash).
    const size_t node = sizeof(CacheKey) + sizeof(uint32_t) + 2 * sizeof(void*);
    return entries_.capacity() * sizeof(Entry) + frozen_.capacity() * sizeof(Estimate) +
           index_.bucket_count() * sizeof(void*) + index_.size() * node;
}

double RadianceCache::reliable_share() const {
    if (frozen_.empty()) return 0.0;
    size_t n = 0;
    for (const Estimate& f : frozen_) n += f.reliable;
    return double(n) / double(frozen_.size());
}

}  // namespace adrrs
