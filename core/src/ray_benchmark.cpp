#include "ray_benchmark.h"

#include <atomic>
#include <chrono>
#include <thread>

namespace adrrs {

namespace {
constexpr size_t kChunk = 4096;  // rays a thread takes at a time

uint64_t replay_one_by_one(const Accelerator& accel, const RayRecorder::Ray* rays, size_t n) {
    uint64_t hits = 0;
    for (size_t i = 0; i < n; ++i) {
        const RayRecorder::Ray& r = rays[i];
        if (r.shadow) {
            hits += accel.occluded(r.origin, r.dir, r.tnear, r.tfar);
        } else {
            RayHit h;
            hits += accel.intersect(r.origin, r.dir, r.tnear, r.tfar, h);
        }
    }
    return hits;
}

uint64_t replay_packets(const Accelerator& accel, const RayRecorder::Ray* rays, size_t n) {
    constexpr int W = Accelerator::kPacketWidth;
    Accelerator::Query closest[W], shadow[W];
    int n_closest = 0, n_shadow = 0;
    RayHit hit[W];
    bool found[W];
    uint64_t hits = 0;
    auto flush_closest = [&] {
        accel.intersect_packet(closest, n_closest, hit, found);
        for (int i = 0; i < n_closest; ++i) hits += found[i];
        n_closest = 0;
    };
    auto flush_shadow = [&] {
        accel.occluded_packet(shadow, n_shadow, found);
        for (int i = 0; i < n_shadow; ++i) hits += found[i];
        n_shadow = 0;
    };
    for (size_t i = 0; i < n; ++i) {
        const RayRecorder::Ray& r = rays[i];
        const Accelerator::Query q{r.origin, r.dir, r.tnear, r.tfar};
        if (r.shadow) {
            shadow[n_shadow++] = q;
            if (n_shadow == W) flush_shadow();
        } else {
            closest[n_closest++] = q;
            if (n_closest == W) flush_closest();
        }
    }
    if (n_closest) flush_closest();
    if (n_shadow) flush_shadow();
    return hits;
}
}  // namespace

double time_raw_queries(const Accelerator& accel, const std::vector<RayRecorder::Ray>& rays, size_t count,
                        uint32_t threads, bool packets) {
    count = std::min(count, rays.size());
    threads = std::max(1u, threads);
    std::atomic<size_t> next{0};
    std::atomic<uint64_t> sink{0};  // keeps the queries from being optimised away
    auto worker = [&] {
        uint64_t hits = 0;
        for (size_t begin = next.fetch_add(kChunk); begin < count; begin = next.fetch_add(kChunk)) {
            const size_t n = std::min(count, begin + kChunk) - begin;
            hits += packets ? replay_packets(accel, &rays[begin], n) : replay_one_by_one(accel, &rays[begin], n);
        }
        sink.fetch_add(hits);
    };
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> pool;
    for (uint32_t t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& th : pool) th.join();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace adrrs
