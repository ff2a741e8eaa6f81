#include "ray_benchmark.h"

#include <atomic>
#include <chrono>
#include <thread>

namespace adrrs {

double time_raw_queries(const Accelerator& accel, const std::vector<RayRecorder::Ray>& rays, size_t count,
                        uint32_t threads) {
    constexpr size_t kChunk = 4096;
    count = std::min(count, rays.size());
    threads = std::max(1u, threads);
    std::atomic<size_t> next{0};
    std::atomic<uint64_t> sink{0};  // keeps the queries from being optimised away
    auto worker = [&] {
        uint64_t hits = 0;
        for (size_t begin = next.fetch_add(kChunk); begin < count; begin = next.fetch_add(kChunk)) {
            const size_t end = std::min(count, begin + kChunk);
            for (size_t i = begin; i < end; ++i) {
                const RayRecorder::Ray& r = rays[i];
                if (r.shadow) {
                    hits += accel.occluded(r.origin, r.dir, r.tnear, r.tfar);
                } else {
                    RayHit h;
                    hits += accel.intersect(r.origin, r.dir, r.tnear, r.tfar, h);
                }
            }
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
