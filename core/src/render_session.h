// A render in the background: start / poll / cancel / wait, the surface a Blender engine drives.
//
// The image is refined in passes (1, 1, 2, 4, ... up to 16 samples per pixel each) so a viewer sees a
// full noisy frame early. Within a pass, threads take 16x16 tiles from a shared counter; every camera
// sample's random numbers depend only on (seed, pixel, sample index), and a pixel's samples are summed in
// sample order by one thread, so the result is bit-identical for any thread count.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "camera.h"
#include "film.h"
#include "path_tracer.h"
#include "render_settings.h"
#include "scene.h"

namespace adrrs {

struct RenderStats {
    uint32_t samples_per_pixel = 0;  // samples every pixel has received
    uint64_t paths = 0, rays = 0, shadow_rays = 0, nonfinite_samples = 0;
    double seconds = 0.0;
    uint32_t threads = 0;
    bool cancelled = false;
};

class RenderSession {
public:
    RenderSession(std::shared_ptr<const CompiledScene> scene, Camera camera, RenderSettings settings);
    ~RenderSession();  // cancels and joins

    void start();  // returns at once; throws if already started
    void cancel();  // returns at once; workers stop within one pixel's samples
    // Waits up to timeout_seconds (< 0: forever). True when the render has finished. Rethrows a worker's error.
    bool wait(double timeout_seconds);
    bool finished() const { return finished_.load(); }
    double progress() const;  // 0..1 of all pixel samples
    RenderStats stats() const;

    const Film& film() const { return film_; }
    const Camera& camera() const { return camera_; }
    const CompiledScene& scene() const { return *scene_; }
    const RayRecorder* recorder() const { return recorder_.get(); }

private:
    void run();
    void render_pass(uint32_t first_sample, uint32_t end_sample, uint32_t thread_count);
    void render_tiles(uint32_t first_sample, uint32_t end_sample, std::atomic<uint32_t>& next_tile,
                      PathCounters& counters);

    std::shared_ptr<const CompiledScene> scene_;
    Camera camera_;
    RenderSettings settings_;
    FilterSampler filter_;
    Film film_;
    std::unique_ptr<RayRecorder> recorder_;
    PathTracer tracer_;

    std::thread coordinator_;
    std::atomic<bool> started_{false}, cancel_{false}, finished_{false};
    std::atomic<uint64_t> done_pixel_samples_{0};
    std::atomic<uint32_t> completed_spp_{0};
    mutable std::mutex mutex_;  // guards counters_, error_, seconds_, and the finished condition
    std::condition_variable finished_cv_;
    PathCounters counters_;
    std::string error_;
    std::chrono::steady_clock::time_point start_time_;
    double seconds_ = 0.0;
    uint32_t thread_count_ = 1;
};

}  // namespace adrrs
