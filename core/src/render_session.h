// A render in the background: start / poll / cancel / wait, the surface a Blender engine drives.
//
// The image is refined in passes (1, 1, 2, 4, ... up to 16 samples per pixel each) so a viewer sees a
// full noisy frame early. Within a pass, threads take 16x16 tiles from a shared counter; every camera
// sample's random numbers depend only on (seed, pixel, sample index), and a pixel's samples are summed in
// sample order by one thread, so the result is bit-identical for any thread count.
//
// In adrrs mode the first passes (training_fraction of the samples) also train the radiance cache and
// the pixel estimate: each tile's records are merged into the cache's training sums in tile order as
// soon as all earlier tiles are merged (independent of the thread count, and only a few tiles' records
// are held at once); after the pass the cache is frozen and the pixel estimate is rebuilt from the
// image so far. The first pass uses classic roulette; later ones already decide with what the earlier
// passes learned. Training samples are ordinary unbiased samples and stay in the image.
// With path guiding (any roulette mode) every pass also teaches the guiding field (guiding_field.h),
// merged in tile order likewise; once a region has learned enough, the tracer samples directions there.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "camera.h"
#include "data_passes.h"
#include "film.h"
#include "guiding_field.h"
#include "image_statistics.h"
#include "path_tracer.h"
#include "pixel_estimate.h"
#include "radiance_cache.h"
#include "render_settings.h"
#include "scene.h"

namespace adrrs {

// What an adrrs render's training produced, kept so a later render of the same scene from the same
// camera with only the weight window changed can skip training (RenderSession's `prior`). Immutable.
struct TrainedAdjoint {
    std::shared_ptr<const CompiledScene> scene;
    Camera camera;
    RenderSettings settings;
    std::shared_ptr<const RadianceCache> cache;
    std::shared_ptr<const GuidingField> guiding;  // null without path guiding
    PixelEstimate pixels;
    ImageStatistics image;  // ears: the image's variance and cost per sample
    uint32_t training_samples = 0;
    uint64_t sample_end = 0;  // sample indices [.., sample_end) of the seed went into the cache
    // Empty when this training serves a render of (scene, camera, settings); else why it does not.
    std::string mismatch(const CompiledScene* scene, const Camera& camera, const RenderSettings& settings) const;
};

struct RenderStats {
    uint32_t samples_per_pixel = 0;  // samples every pixel has received
    PathCounters counters;
    double seconds = 0.0;
    uint32_t threads = 0;
    bool cancelled = false, time_limit_reached = false;
    // ADRRS
    uint32_t training_samples = 0;  // samples per pixel spent training
    uint32_t pixel_estimate_samples = 0;  // samples per pixel the pixel estimate I in use was built from
    uint32_t passes_done = 0;  // complete passes over the image
    uint32_t training_passes = 0;  // passes that train (planned; the actual count once training ended)
    bool training = false;  // a training pass is running
    double training_seconds = 0.0;
    size_t cache_cells = 0, cache_bytes = 0, cache_levels = 0, cache_cells_dropped = 0;
    double cache_reliable_share = 0.0;
    // EARS: the image's relative variance and cost (rays) per camera sample, sqrt(cost / variance)
    double image_relative_variance = 0.0, image_cost = 0.0, ears_image_factor = 0.0;
    // Path guiding
    size_t guiding_leaves = 0, guiding_bytes = 0;
    uint64_t guiding_records = 0;
    size_t guiding_fraction_sides = 0;  // leaf sides that learned their own mixing fraction
    double guiding_fraction_mean = 0.0;  // the mean of those fractions
    double guiding_learning_seconds = 0.0;  // the time the guide learned in (0: no guide learned here)
    uint32_t guiding_learning_samples = 0;  // ... and the samples per pixel
    // Adaptive sampling
    uint32_t adaptive_min_samples = 0;  // before a pixel may stop (0: adaptive sampling off)
    double adaptive_active_share = 1.0;  // pixels still sampling after the latest check
    double mean_samples = 0.0;  // samples per pixel taken, over all pixels
};

class RenderSession {
public:
    // prior: an earlier render's training; used (no training passes) when it matches this render in
    // everything but the weight window, else ignored with the reason in skipped().
    RenderSession(std::shared_ptr<const CompiledScene> scene, Camera camera, RenderSettings settings,
                  std::shared_ptr<const TrainedAdjoint> prior = nullptr);
    ~RenderSession();  // cancels and joins

    void start();  // returns at once; throws if already started
    void cancel();  // returns at once; workers stop within one pixel's samples
    // Waits up to timeout_seconds (< 0: forever). True when the render has finished. Rethrows a worker's error.
    bool wait(double timeout_seconds);
    bool finished() const { return finished_.load(); }
    double progress() const;  // 0..1 of all pixel samples
    RenderStats stats() const;

    // Debug view of what the cache learned: L_r at each pixel's primary hit (RGB) and 1 in alpha where the
    // entry is reliable. out[height][width][4]; zero where there is no hit or no cache.
    void cache_image(float* out) const;

    // A data pass (settings.data_passes must hold it) as rows top to bottom, (height, width, channels).
    void data_pass(DataPass p, float* out) const;

    const Film& film() const { return film_; }
    const Camera& camera() const { return camera_; }
    const CompiledScene& scene() const { return *scene_; }
    const RayRecorder* recorder() const { return recorder_.get(); }
    // Why work the settings asked for was skipped or shortened (empty: nothing skipped).
    std::vector<std::string> skipped() const;
    // This render's training once it has ended (the prior it reused, if it reused one); null before,
    // when cancelled during training, and outside adrrs mode.
    std::shared_ptr<const TrainedAdjoint> trained() const;
    bool reused_training() const { return reused_; }
    // Why a prior given to the constructor was not used (empty: none given, or used).
    const std::string& prior_mismatch() const { return prior_note_; }

    // Sessions of this process that exist, and those whose render threads run: what the add-on's tests
    // check after the artist leaves the viewport's Rendered mode (nothing may keep running or stay alive).
    static uint32_t sessions_alive() { return alive_.load(); }
    static uint32_t sessions_running() { return running_.load(); }

private:
    static std::atomic<uint32_t> alive_, running_;
    // Counts this session in alive_ from its first member's construction to its last member's destruction
    // (also when the constructor throws).
    struct AliveCount {
        AliveCount() { alive_.fetch_add(1); }
        ~AliveCount() { alive_.fetch_sub(1); }
    };

    void cached_adjoint(float* out, int channels) const;  // cache_image, with RGB only for channels == 3
    void run();
    void render_pass(uint32_t first_sample, uint32_t end_sample, bool training);
    CameraRay camera_sample(uint32_t fx, uint32_t fy, Sampler& sampler) const;
    void add_sample(uint32_t x, uint32_t y, uint32_t s, const PathSample& ps, const PrimaryHit* primary,
                    const DecisionTally* decisions, uint32_t tree_paths);
    void render_tiles(uint32_t first_sample, uint32_t end_sample, bool training, std::atomic<uint32_t>& next_tile,
                      PathCounters& counters);
    void finish_training_pass(uint32_t samples);
    // After a pass that did not train: I rebuilt from the whole image (pixel_estimate_refresh).
    void refresh_pixel_estimate(uint32_t samples);
    PixelEstimate pixel_estimate_from_film() const;  // I from the image so far (training and rebuilds alike)
    void finish_guiding_pass();
    // Adaptive sampling, between passes: which pixels still sample; false when none does.
    bool update_active_pixels();
    void tile_finished(uint32_t tile);
    bool should_stop();
    uint32_t num_tiles() const;

    AliveCount alive_count_;
    std::shared_ptr<const CompiledScene> scene_;
    std::string skipped_training_;  // before settings_: effective_settings() fills it
    Camera camera_;
    RenderSettings settings_;
    FilterSampler filter_;
    Film film_;
    DataPassFilm data_film_;  // only the passes settings_.data_passes asks for
    std::unique_ptr<RayRecorder> recorder_;
    PathTracer tracer_;

    // ADRRS state: written by the coordinator between passes, read by workers during passes.
    std::shared_ptr<RadianceCache> cache_;  // trained by this render
    std::shared_ptr<const RadianceCache> lookup_;  // what decisions read: cache_, or the prior's
    bool cache_ready_ = false;
    bool reused_ = false;
    uint64_t sample_offset_ = 0;  // added to sample indices for the random numbers (settings, or after a prior)
    std::string prior_note_, shortened_;
    std::shared_ptr<const TrainedAdjoint> trained_;  // guarded by mutex_
    PixelEstimate pixel_estimate_;
    uint32_t pixel_estimate_samples_ = 0;  // samples per pixel pixel_estimate_ was built from
    ImageStatistics image_;  // ears: the latest training pass's (its sums written by workers, per pixel)
    // Training records per tile, merged into the cache in tile order as soon as every earlier tile is
    // merged (memory stays at a few tiles' records, and the order is thread-count independent).
    std::vector<std::vector<CacheRecord>> tile_records_;
    std::vector<std::vector<GuidingRecord>> tile_guide_records_;
    std::shared_ptr<GuidingField> guiding_;  // trained by this render (null: no guiding, or the prior's)
    std::shared_ptr<const GuidingField> guide_lookup_;  // what the tracer samples from
    bool guide_ready_ = false;  // guide_lookup_ has learned at least one pass
    bool guide_learning_ = true;  // guiding_ still records (the first guiding_learn_fraction of the render)
    double guide_learning_seconds_ = -1.0;  // when it stopped learning, < 0 before (guarded by mutex_)
    uint32_t guide_learning_samples_ = 0;
    std::vector<char> tile_done_;
    uint32_t merge_cursor_ = 0;
    mutable std::mutex cache_mutex_;  // the cache's training sums, tile_done_/merge_cursor_, cache_image()

    std::thread coordinator_;
    std::atomic<bool> started_{false}, cancel_{false}, finished_{false}, time_up_{false};
    std::atomic<uint64_t> done_pixel_samples_{0};  // taken, and skipped by adaptive sampling
    std::atomic<uint64_t> taken_pixel_samples_{0};
    // Adaptive sampling: 1 for pixels that still sample (empty: all do), written between passes.
    std::vector<uint8_t> active_;
    uint32_t adaptive_min_ = 0;  // samples before adaptive sampling starts (0: off)
    std::atomic<double> active_share_{1.0};
    std::atomic<uint32_t> completed_spp_{0}, passes_done_{0};
    std::atomic<bool> training_{false};
    mutable std::mutex mutex_;  // guards counters_, error_, seconds_, training_seconds_, and the finished condition
    std::condition_variable finished_cv_;
    PathCounters counters_;
    std::string error_;
    std::chrono::steady_clock::time_point start_time_, deadline_;
    double seconds_ = 0.0, training_seconds_ = 0.0;
    uint32_t training_samples_ = 0;  // samples per pixel that trained (set when training ends)
    uint32_t training_passes_ = 0;  // planned at start, the actual count when training ends
    uint32_t thread_count_ = 1;
};

}  // namespace adrrs
