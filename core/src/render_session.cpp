#include "render_session.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <stdexcept>
#include <vector>

#include "adaptive_sampling.h"
#include "ray_offset.h"

namespace adrrs {

namespace {
constexpr uint32_t kTileSize = 16;
// Camera samples trace_batch takes at once: enough to fill packets for several bounces, few enough that
// the paths in flight stay in the core's caches.
constexpr size_t kBatchSamples = 512;

CacheSettings cache_settings(const RenderSettings& s, const CompiledScene& scene) {
    CacheSettings c;
    c.resolution = s.cache_resolution;
    // Automatic bins: one for a diffuse-only scene, 16 otherwise for ADRRS's means; one for EARS, whose
    // second moments and costs need many samples per entry (with 16 bins on the glossy box 43% of its
    // decisions came from coarse levels, and efficiency was 7.2 against 9.1 with one bin).
    const bool one_bin = scene.diffuse_only() || s.roulette == RouletteMode::Ears;
    c.directional_bins = s.cache_directions ? s.cache_directions : (one_bin ? 1u : 16u);
    c.min_samples = s.cache_min_samples;
    c.max_relative_error = s.cache_max_relative_error;
    c.max_bytes = size_t(double(s.cache_max_megabytes) * double(1 << 20));
    return c;
}

// The pass schedule: 1, 1, 2, 4, ... max_pass_samples per pass, and a pass that would cross a sample
// where the render changes between passes ends there: the training budget (training_end) and the end of
// the guide's learning (learning_end; 0: none). Shared by the render loop and the planned pass count the
// progress display shows.
uint32_t pass_end(uint32_t first, uint32_t size, uint32_t samples, uint32_t training_end, uint32_t learning_end) {
    uint32_t end = std::min(samples, first + size);
    for (const uint32_t boundary : {training_end, learning_end})
        if (first < boundary) end = std::min(end, boundary);
    return end;
}

uint32_t next_pass_size(uint32_t end, uint32_t size, uint32_t max_size) {
    return end > 1 ? std::min(max_size, size * 2) : size;
}

uint32_t count_training_passes(uint32_t budget, uint32_t learning_end, uint32_t samples, uint32_t max_size) {
    uint32_t passes = 0;
    for (uint32_t first = 0, size = 1; first < budget; ++passes) {
        first = pass_end(first, size, samples, budget, learning_end);
        size = next_pass_size(first, size, max_size);
    }
    return passes;
}

// The sample the guide learns up to: the first guiding_learn_fraction of them (rounded, at least one).
uint32_t guide_learning_end(const RenderSettings& s) {
    return uint32_t(std::max<long>(1, std::lround(double(s.guiding_learn_fraction) * double(s.samples))));
}

// ADRRS decides at vertices past the primary hit. When no path can reach one (max_depth <= 1: the
// primary hit's continuation ends at the next surface; or nothing reflects), training the cache is pure
// cost: render with classic roulette instead (the same expected image) and say why.
RenderSettings effective_settings(const RenderSettings& s, const CompiledScene& scene, std::string& skipped) {
    RenderSettings out = s;
    if (trains_cache(s.roulette)) {
        const std::string what = s.roulette == RouletteMode::Ears ? "ears" : "adrrs";
        if (s.max_depth <= 1)
            skipped = what + " training: max_depth <= 1 leaves no vertex to decide at (classic roulette used)";
        else if (!scene.reflective())
            skipped = what + " training: no material reflects light (classic roulette used)";
        if (!skipped.empty()) out.roulette = RouletteMode::Classic;
    }
    if (s.guiding && (s.max_depth <= 1 || !scene.reflective())) {
        out.guiding = false;  // no continuation to guide
        const char* note = "path guiding: no path scatters more than once here (off)";
        skipped = skipped.empty() ? note : skipped + "; " + note;
    }
    return out;
}
}  // namespace

std::atomic<uint32_t> RenderSession::alive_{0}, RenderSession::running_{0};

std::string TrainedAdjoint::mismatch(const CompiledScene* s, const Camera& c, const RenderSettings& r) const {
    if (s != scene.get()) return "the scene changed";
    Camera normalised = c;  // validate() fills in the defaults (the whole frame as border) the session has
    try {
        normalised.validate();
    } catch (const std::exception&) {
        return "the camera is not valid";
    }
    if (!camera.same_view(normalised)) return "the camera or the image size changed";
    if (!settings.same_training(r)) return "settings other than the weight window changed";
    return {};
}

RenderSession::RenderSession(std::shared_ptr<const CompiledScene> scene, Camera camera, RenderSettings settings,
                             std::shared_ptr<const TrainedAdjoint> prior)
    : scene_(std::move(scene)),
      camera_((camera.validate(), camera)),
      settings_((settings.validate(), effective_settings(settings, *scene_, skipped_training_))),
      filter_(settings_.filter, settings_.filter_width),
      film_(camera_.image_width(), camera_.image_height(), settings_.adaptive_threshold > 0.f),
      data_film_(camera_.image_width(), camera_.image_height(), settings_.data_passes),
      recorder_(settings_.record_rays ? std::make_unique<RayRecorder>(settings_.record_rays) : nullptr),
      tracer_(*scene_, settings_, recorder_.get()),
      sample_offset_(settings_.sample_offset) {
    if (settings_.adaptive_threshold > 0.f)
        adaptive_min_ =
            adaptive_min_samples(settings_.adaptive_threshold, settings_.adaptive_min_samples, settings_.samples);
    if (settings_.guiding) guiding_ = std::make_shared<GuidingField>(scene_->bounds(), GuidingSettings{});
    guide_lookup_ = guiding_;
    if (!trains_cache(settings_.roulette)) return;
    if (prior) {
        prior_note_ = prior->mismatch(scene_.get(), camera_, settings_);
        if (prior_note_.empty()) {
            lookup_ = prior->cache;
            pixel_estimate_ = prior->pixels;
            pixel_estimate_samples_ = prior->training_samples;
            image_ = prior->image;
            cache_ready_ = reused_ = true;
            // The prior trained on sample indices [offset, offset + t) of this seed (the offset is a training
            // setting, so it is this render's too): decisions must not see the random numbers the cache was
            // learned from (that would correlate them with the paths they decide on), so this render's
            // samples continue after them.
            sample_offset_ = prior->sample_end;
            trained_ = prior;
            guiding_.reset();
            guide_lookup_ = prior->guiding;
            guide_ready_ = guide_lookup_ != nullptr;
            return;
        }
    }
    cache_ = std::make_shared<RadianceCache>(scene_->bounds(), cache_settings(settings_, *scene_));
    lookup_ = cache_;
}

std::vector<std::string> RenderSession::skipped() const {
    std::vector<std::string> out;
    if (!skipped_training_.empty()) out.push_back(skipped_training_);
    if (reused_)
        out.push_back("adrrs training: reused from the previous render (nothing but the weight window changed)");
    std::lock_guard<std::mutex> lock(mutex_);
    if (!shortened_.empty()) out.push_back(shortened_);
    return out;
}

std::shared_ptr<const TrainedAdjoint> RenderSession::trained() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return trained_;
}

RenderSession::~RenderSession() {
    cancel();
    if (coordinator_.joinable()) coordinator_.join();
}

void RenderSession::start() {
    if (started_.exchange(true)) throw std::runtime_error("this render session was already started");
    thread_count_ = settings_.threads ? settings_.threads : std::max(1u, std::thread::hardware_concurrency());
    training_passes_ = count_training_passes(settings_.training_samples(), guiding_ ? guide_learning_end(settings_) : 0,
                                             settings_.samples, settings_.max_pass_samples);
    start_time_ = std::chrono::steady_clock::now();
    deadline_ = settings_.time_limit > 0.0
                    ? start_time_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>(settings_.time_limit))
                    : std::chrono::steady_clock::time_point::max();
    running_.fetch_add(1);
    coordinator_ = std::thread([this] { run(); });
}

void RenderSession::cancel() { cancel_.store(true); }

bool RenderSession::should_stop() {
    if (cancel_.load(std::memory_order_relaxed) || time_up_.load(std::memory_order_relaxed)) return true;
    if (std::chrono::steady_clock::now() >= deadline_) {
        time_up_.store(true);
        return true;
    }
    return false;
}

bool RenderSession::wait(double timeout_seconds) {
    if (!started_.load()) throw std::runtime_error("the render session was not started");
    std::unique_lock<std::mutex> lock(mutex_);
    auto done = [this] { return finished_.load(); };
    if (timeout_seconds < 0.0)
        finished_cv_.wait(lock, done);
    else if (!finished_cv_.wait_for(lock, std::chrono::duration<double>(timeout_seconds), done))
        return false;
    if (!error_.empty()) throw std::runtime_error("render failed: " + error_);
    return true;
}

double RenderSession::progress() const {
    const double total = double(film_.width()) * film_.height() * settings_.samples;
    return std::min(1.0, double(done_pixel_samples_.load()) / total);
}

RenderStats RenderSession::stats() const {
    RenderStats s;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        s.samples_per_pixel = completed_spp_.load();
        s.counters = counters_;
        s.seconds = finished_.load() ? seconds_
                    : started_.load()
                        ? std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time_).count()
                        : 0.0;
        s.training_seconds = training_seconds_;
        s.training_samples = training_samples_;
        s.training_passes = training_passes_;
    }
    s.passes_done = passes_done_.load();
    s.training = training_.load() && !finished_.load();
    s.threads = thread_count_;
    s.cancelled = cancel_.load();
    s.time_limit_reached = time_up_.load();
    if (lookup_) {
        std::lock_guard<std::mutex> lock(cache_mutex_);
        s.cache_cells = lookup_->cells();
        s.cache_levels = lookup_->levels();
        s.cache_cells_dropped = lookup_->cells_dropped();
        s.cache_bytes = lookup_->bytes();
        s.cache_reliable_share = lookup_->reliable_share();
        s.pixel_estimate_samples = pixel_estimate_.valid() ? pixel_estimate_samples_ : 0;
        if (image_.valid()) {
            s.image_relative_variance = image_.relative_variance();
            s.image_cost = image_.cost();
            s.ears_image_factor = image_.ears_factor();
        }
    }
    if (guide_lookup_) {
        std::lock_guard<std::mutex> lock(cache_mutex_);
        s.guiding_leaves = guide_lookup_->leaves();
        s.guiding_bytes = guide_lookup_->bytes();
        s.guiding_records = guide_lookup_->records();
        s.guiding_fraction_mean = guide_lookup_->mean_fraction(s.guiding_fraction_sides);
    }
    {
        std::lock_guard<std::mutex> lock(mutex_);
        // Still learning (or stopped while it did): all of the render so far.
        const bool learning = guiding_ && guide_learning_seconds_ < 0.0;
        s.guiding_learning_seconds = learning ? s.seconds : std::max(0.0, guide_learning_seconds_);
        s.guiding_learning_samples = learning ? completed_spp_.load() : guide_learning_samples_;
    }
    s.adaptive_min_samples = adaptive_min_;
    s.adaptive_active_share = active_share_.load();
    s.mean_samples = double(taken_pixel_samples_.load()) / (double(film_.width()) * film_.height());
    return s;
}

void RenderSession::run() {
    std::string error;
    try {
        // Training budget: training_fraction of the samples, and with a time limit also of the time
        // (checked between passes, so at least one pass trains).
        const uint32_t budget = reused_ ? 0 : settings_.training_samples();
        const double training_time =
            settings_.time_limit > 0.0 ? settings_.training_fraction * settings_.time_limit : 0.0;
        bool training = budget > 0;
        training_.store(training);
        // The pass that would cross the guide's learning end stops there (doubling passes would
        // otherwise learn for up to twice the share).
        const uint32_t learning_end = guide_learning_end(settings_);
        uint32_t first = 0, pass = 1;
        while (first < settings_.samples && !should_stop()) {
            const uint32_t end = pass_end(first, pass, settings_.samples, training ? budget : 0,
                                          guiding_ && guide_learning_ ? learning_end : 0);
            render_pass(first, end, training);
            if (should_stop()) break;
            completed_spp_.store(end);
            passes_done_.fetch_add(1);
            if (guiding_ && guide_learning_) {
                finish_guiding_pass();
                // The guide learns in the first guiding_learn_fraction of the samples (and of the time):
                // learning costs a record per scattering, and a guide learned from that much rarely
                // improves enough to pay for more.
                const double elapsed =
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time_).count();
                if (end >= learning_end || (settings_.time_limit > 0.0 &&
                                            elapsed >= settings_.guiding_learn_fraction * settings_.time_limit)) {
                    guide_learning_ = false;
                    std::lock_guard<std::mutex> lock(mutex_);
                    guide_learning_seconds_ = elapsed;
                    guide_learning_samples_ = end;
                }
            }
            if (training) {
                finish_training_pass(end);
                const double elapsed =
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time_).count();
                // Direct light dominating (little came after more than one bounce): the decisions have
                // little to win, so the first pass is all the training there is.
                bool direct_dominates = false;
                double indirect_share = 0.0;
                if (passes_done_.load() == 1 && end < budget) {
                    std::lock_guard<std::mutex> lock(mutex_);
                    const double total = counters_.direct_light + counters_.indirect_light;
                    indirect_share = total > 0.0 ? counters_.indirect_light / total : 0.0;
                    direct_dominates = total > 0.0 && indirect_share < settings_.min_indirect_share;
                }
                if (end >= budget || direct_dominates || (training_time > 0.0 && elapsed >= training_time)) {
                    training = false;
                    auto trained = std::make_shared<TrainedAdjoint>();
                    trained->scene = scene_;
                    trained->camera = camera_;
                    trained->settings = settings_;
                    trained->cache = cache_;
                    // The guide may still be learning: its snapshot is taken when the render ends.
                    trained->pixels = pixel_estimate_;
                    trained->image = image_;
                    trained->training_samples = end;
                    trained->sample_end = sample_offset_ + end;
                    std::lock_guard<std::mutex> lock(mutex_);
                    training_seconds_ = elapsed;
                    training_samples_ = end;
                    training_passes_ = passes_done_.load();
                    training_.store(false);
                    if (cache_) trained_ = std::move(trained);  // outside adrrs mode nothing is reused
                    if (direct_dominates) {
                        char share[32];
                        std::snprintf(share, sizeof share, "%.1f%%", 100.0 * indirect_share);
                        shortened_ = std::string(
                                         "adrrs training: shortened to one pass, direct light dominates "
                                         "(indirect share ") +
                                     share + ")";
                    }
                }
            } else {
                refresh_pixel_estimate(end);
            }
            first = end;
            pass = next_pass_size(end, pass, settings_.max_pass_samples);
            // Adaptive sampling once training is over (the cache and I learn from every pixel alike).
            if (adaptive_min_ && !training && end >= adaptive_min_ && end < settings_.samples &&
                !update_active_pixels()) {
                // Every pixel converged: the render is done (progress says so).
                done_pixel_samples_.store(uint64_t(film_.width()) * film_.height() * settings_.samples);
                break;
            }
        }
    } catch (const std::exception& e) {
        error = e.what();
    } catch (...) {
        error = "unknown error in the render thread";
    }
    tile_records_.clear();
    tile_records_.shrink_to_fit();
    tile_guide_records_.clear();
    tile_guide_records_.shrink_to_fit();
    {
        std::lock_guard<std::mutex> lock(mutex_);
        if (trained_ && guiding_ && !reused_) {
            // What a re-render reuses: the guide as it ended, and the sample indices it learned from.
            auto t = std::make_shared<TrainedAdjoint>(*trained_);
            t->guiding = std::make_shared<const GuidingField>(*guiding_);
            t->sample_end = sample_offset_ + completed_spp_.load();
            trained_ = std::move(t);
        }
    }
    std::lock_guard<std::mutex> lock(mutex_);
    error_ = error;
    seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time_).count();
    if (cache_ && training_samples_ == 0) {  // stopped while still training
        training_seconds_ = seconds_;
        training_samples_ = completed_spp_.load();
    }
    finished_.store(true);
    running_.fetch_sub(1);
    finished_cv_.notify_all();
}

bool RenderSession::update_active_pixels() {
    const size_t n = size_t(film_.width()) * film_.height();
    std::vector<float> noise(n);
    for (size_t i = 0; i < n; ++i) noise[i] = film_.noise(i);
    const size_t active = active_pixels(noise, film_.width(), film_.height(), settings_.adaptive_threshold, active_);
    active_share_.store(double(active) / double(n));
    return active > 0;
}

uint32_t RenderSession::num_tiles() const {
    return ((film_.width() + kTileSize - 1) / kTileSize) * ((film_.height() + kTileSize - 1) / kTileSize);
}

void RenderSession::tile_finished(uint32_t tile) {
    // Workers add to the training sums while others look up the frozen tables: the two are separate
    // structures, and freeze() runs only between passes.
    std::lock_guard<std::mutex> lock(cache_mutex_);
    tile_done_[tile] = 1;
    while (merge_cursor_ < tile_done_.size() && tile_done_[merge_cursor_]) {
        if (cache_ && merge_cursor_ < tile_records_.size()) {
            std::vector<CacheRecord>& records = tile_records_[merge_cursor_];
            cache_->add(records);
            std::vector<CacheRecord>().swap(records);
        }
        if (guiding_ && merge_cursor_ < tile_guide_records_.size()) {
            std::vector<GuidingRecord>& records = tile_guide_records_[merge_cursor_];
            guiding_->add(records);
            std::vector<GuidingRecord>().swap(records);
        }
        ++merge_cursor_;
    }
}

void RenderSession::finish_training_pass(uint32_t samples) {
    std::lock_guard<std::mutex> lock(cache_mutex_);
    if (merge_cursor_ != tile_done_.size()) throw std::logic_error("training pass finished with unmerged tiles");
    if (!cache_) return;
    cache_->freeze();
    if (settings_.cache_poison != CachePoison::None)
        cache_->poison(settings_.cache_poison, settings_.cache_poison_scale);
    pixel_estimate_ = pixel_estimate_from_film();
    pixel_estimate_samples_ = samples;
    // EARS: the pass's variance per sample against the estimate rebuilt with it (image_statistics.h);
    // the latest pass's, as it rendered under the decisions the next pass refines.
    if (image_.collecting()) {
        std::vector<float> scale = pixel_estimate_.values();
        for (float& v : scale) v = relative_error_scale(v);
        image_.summarize(scale);
    }
    cache_ready_ = true;
}

PixelEstimate RenderSession::pixel_estimate_from_film() const {
    return PixelEstimate(film_, int(settings_.pixel_estimate_radius), settings_.pixel_estimate_floor);
}

// The training passes' I holds a few samples per pixel; the render's later passes would decide against
// that noise for the rest of the render. Rebuilt from every sample so far (doubling by default, so a
// render rebuilds it a handful of times), I stays unbiased to decide with: a pass's decisions read only
// earlier passes' samples, never the paths they decide on. The cache stays the training passes'. In the
// bench scenes (10 s, 3 seeds, same run) ADRRS went 8.1 -> 8.8 on the glossy box, 1.23 -> 1.33 on the two
// rooms, 109.5 -> 109.7 on the Cornell box; EARS 8.9 -> 8.9, 1.16 -> 1.21, 114 -> 118.
void RenderSession::refresh_pixel_estimate(uint32_t samples) {
    const float factor = settings_.pixel_estimate_refresh;
    if (!cache_ready_ || factor <= 0.f || double(samples) < double(factor) * double(pixel_estimate_samples_)) return;
    PixelEstimate fresh = pixel_estimate_from_film();
    std::lock_guard<std::mutex> lock(cache_mutex_);  // the data pass reads I while the render runs
    pixel_estimate_ = std::move(fresh);
    pixel_estimate_samples_ = samples;
}

void RenderSession::finish_guiding_pass() {
    std::lock_guard<std::mutex> lock(cache_mutex_);
    if (merge_cursor_ != tile_done_.size()) throw std::logic_error("guiding pass finished with unmerged tiles");
    guiding_->end_pass();
    guide_ready_ = true;
}

void RenderSession::render_pass(uint32_t first_sample, uint32_t end_sample, bool training) {
    const bool guide_learns = guiding_ && guide_learning_;
    if ((training && cache_) || guide_learns) {
        if (training && cache_)
            tile_records_.assign(num_tiles(), {});
        else
            tile_records_.clear();  // the cache is frozen: nothing more merges into it
        if (guide_learns)
            tile_guide_records_.assign(num_tiles(), {});
        else
            tile_guide_records_.clear();
        tile_done_.assign(num_tiles(), 0);
        merge_cursor_ = 0;
    }
    if (training && cache_ && settings_.roulette == RouletteMode::Ears) {
        std::lock_guard<std::mutex> lock(cache_mutex_);
        image_.begin(size_t(film_.width()) * film_.height());
    }
    std::atomic<uint32_t> next_tile{0};
    std::vector<PathCounters> per_thread(thread_count_);
    std::vector<std::string> errors(thread_count_);
    auto worker = [&](uint32_t t) {
        try {
            PathCounters local;  // on this thread's stack: counters in a shared vector would false-share
            render_tiles(first_sample, end_sample, training, next_tile, local);
            per_thread[t] = local;
        } catch (const std::exception& e) {
            errors[t] = e.what();
            cancel_.store(true);
        }
    };
    std::vector<std::thread> threads;
    threads.reserve(thread_count_);
    for (uint32_t t = 1; t < thread_count_; ++t) threads.emplace_back(worker, t);
    worker(0);
    for (std::thread& th : threads) th.join();

    std::lock_guard<std::mutex> lock(mutex_);
    for (const PathCounters& c : per_thread) counters_ += c;
    for (const std::string& e : errors)
        if (!e.empty()) throw std::runtime_error(e);
}

// A camera sample's ray and its numbers (the camera's drawn first).
CameraRay RenderSession::camera_sample(uint32_t fx, uint32_t fy, Sampler& sampler) const {
    float jx, jy, lens_u = 0.5f, lens_v = 0.5f;
    sampler.camera(CameraPair::Pixel, jx, jy);
    jx = filter_.sample(jx);
    jy = filter_.sample(jy);
    // The lens's two numbers only with depth of field: pinhole images keep their numbers.
    if (camera_.has_depth_of_field()) sampler.camera(CameraPair::Lens, lens_u, lens_v);
    return camera_.generate_ray(float(fx) + 0.5f + jx, float(fy) + 0.5f + jy, lens_u, lens_v);
}

// What one finished camera sample adds to the image and the data passes.
void RenderSession::add_sample(uint32_t x, uint32_t y, uint32_t s, const PathSample& ps, const PrimaryHit* primary,
                               const DecisionTally* decisions, uint32_t tree_paths) {
    film_.add(x, y, ps.radiance, ps.alpha);
    if (primary) {
        const MistFactor mist{settings_.mist_start, settings_.mist_depth, settings_.mist_falloff};
        data_film_.add(x, y, *primary, camera_.to_camera_forward(primary->normal),
                       mist(primary->hit, camera_.distance(primary->position)));
    }
    if (decisions) data_film_.add(x, y, *decisions, tree_paths);
    if (film_.has_half_buffer() && s % 2 == 0) film_.add_half(x, y, ps.radiance);
}

void RenderSession::render_tiles(uint32_t first_sample, uint32_t end_sample, bool training,
                                 std::atomic<uint32_t>& next_tile, PathCounters& counters) {
    const uint32_t w = film_.width(), h = film_.height();
    const uint32_t tiles_x = (w + kTileSize - 1) / kTileSize;
    const uint32_t tiles = num_tiles();
    SampleContext ctx;
    ctx.cache = lookup_.get();
    ctx.decide = lookup_ && cache_ready_;
    const bool ears = settings_.roulette == RouletteMode::Ears;
    if (ears) {
        ctx.image_factor = float(image_.ears_factor());
        ctx.decide = ctx.decide && ctx.image_factor > 0.f;  // measured in the first training pass
    }
    ctx.guide = guide_ready_ ? guide_lookup_.get() : nullptr;
    PrimaryHit primary;
    if (data_film_.wants_primary()) ctx.primary = &primary;
    DecisionTally decisions;
    if (data_film_.wants_decisions()) ctx.decisions = &decisions;
    LightSplit light;
    if (data_film_.wants_light()) ctx.light = &light;
    std::vector<BatchSample> batch;
    std::vector<BatchResult> results;
    std::vector<uint32_t> batch_pixel;  // x + y * w of each batch sample
    uint64_t pending_done = 0, pending_taken = 0;  // pixel samples of rows not yet added to the counters
    auto count_rows = [&] {
        done_pixel_samples_.fetch_add(pending_done, std::memory_order_relaxed);
        taken_pixel_samples_.fetch_add(pending_taken, std::memory_order_relaxed);
        pending_done = pending_taken = 0;
    };
    // The waiting samples, whole pixels of one tile in order: the same batches on any thread count.
    auto trace_waiting = [&] {
        if (batch.empty()) return;
        results.resize(batch.size());
        tracer_.trace_batch(batch.data(), batch.size(), counters, ctx, results.data());
        const uint32_t per_pixel = end_sample - first_sample;
        for (size_t i = 0; i < batch.size(); ++i) {
            const BatchResult& r = results[i];
            const uint32_t bx = batch_pixel[i] % w, by = batch_pixel[i] / w;
            add_sample(bx, by, first_sample + uint32_t(i % per_pixel), r.sample, ctx.primary ? &r.primary : nullptr,
                       ctx.decisions ? &r.decisions : nullptr, r.tree_paths);
        }
        batch.clear();
        batch_pixel.clear();
    };
    for (uint32_t tile = next_tile.fetch_add(1); tile < tiles; tile = next_tile.fetch_add(1)) {
        ctx.records = (training && cache_) ? &tile_records_[tile] : nullptr;
        ctx.guide_records = (guiding_ && guide_learning_) ? &tile_guide_records_[tile] : nullptr;
        ctx.guide_learner = guiding_.get();
        // Breadth first where nothing is recorded on the way back (EARS's image statistics count each
        // sample's rays: those passes train, too).
        const bool batched = settings_.batched && PathTracer::batchable(ctx) && !image_.collecting();
        const uint32_t x0 = (tile % tiles_x) * kTileSize, y0 = (tile / tiles_x) * kTileSize;
        const uint32_t x1 = std::min(w, x0 + kTileSize), y1 = std::min(h, y0 + kTileSize);
        for (uint32_t y = y0; y < y1; ++y) {
            uint32_t sampled = 0;  // pixels of the row adaptive sampling left active
            for (uint32_t x = x0; x < x1; ++x) {
                if (should_stop()) return;
                if (!active_.empty() && !active_[size_t(y) * w + x]) continue;
                ++sampled;
                const uint32_t fx = camera_.border_x0 + x, fy = camera_.border_y0 + y;
                // Keyed on the full-frame pixel so a border render reproduces the same pixels.
                const uint64_t pixel = uint64_t(fy) * camera_.width + fx;
                if (first_sample == 0 && data_film_.wants_centre()) {
                    // Not a sample (no random numbers, not in the image or the statistics' paths).
                    PathCounters uncounted;
                    const PrimaryHit centre =
                        tracer_.first_surface(camera_.generate_ray(float(fx) + 0.5f, float(fy) + 0.5f), uncounted);
                    data_film_.set_centre(x, y, centre, camera_.view_depth(centre.position));
                }
                if (pixel_estimate_.valid())
                    ctx.pixel = ears ? relative_error_scale(pixel_estimate_.at(x, y)) : pixel_estimate_.at(x, y);
                for (uint32_t s = first_sample; s < end_sample; ++s) {
                    Sampler sampler(settings_.sample_pattern, settings_.seed, pixel, uint64_t(s) + sample_offset_);
                    const CameraRay ray = camera_sample(fx, fy, sampler);
                    if (batched) {
                        batch.push_back({ray, sampler, ctx.pixel});
                        batch_pixel.push_back(y * w + x);
                        continue;
                    }
                    const uint64_t rays_before = counters.rays;
                    decisions = DecisionTally{};
                    const PathSample ps = tracer_.trace(ray, sampler, counters, ctx);
                    add_sample(x, y, s, ps, ctx.primary, ctx.decisions, ctx.tree_paths);
                    if (ctx.light) data_film_.add(x, y, light);
                    if (image_.collecting())
                        image_.add(size_t(y) * w + x, double(ps.radiance.mean()), double(counters.rays - rays_before));
                }
                if (batch.size() >= kBatchSamples) trace_waiting();
            }
            // Per row, not per pixel: a shared counter touched every few rays costs cache-line traffic. Rows
            // count once their samples are traced (a cancel drops those still waiting).
            pending_done += uint64_t(x1 - x0) * (end_sample - first_sample);
            pending_taken += uint64_t(sampled) * (end_sample - first_sample);
            if (y + 1 == y1) trace_waiting();
            if (batch.empty()) count_rows();
        }
        if (ctx.records || ctx.guide_records) tile_finished(tile);
    }
}

void RenderSession::cache_image(float* out) const { cached_adjoint(out, 4); }

void RenderSession::cached_adjoint(float* out, int channels) const {
    const uint32_t w = film_.width(), h = film_.height();
    std::fill(out, out + size_t(w) * h * channels, 0.f);
    if (!lookup_) return;
    std::lock_guard<std::mutex> lock(cache_mutex_);
    for (uint32_t y = 0; y < h; ++y)
        for (uint32_t x = 0; x < w; ++x) {
            const CameraRay ray =
                camera_.generate_ray(float(camera_.border_x0 + x) + 0.5f, float(camera_.border_y0 + y) + 0.5f);
            RayHit hit;
            if (!ray.valid || !scene_->accel().intersect(ray.origin, ray.dir, ray.tnear, ray.tfar, hit)) continue;
            const SurfaceHit s = scene_->surface(hit, ray.dir);
            const RadianceCache::Estimate e =
                lookup_->lookup(lookup_->point(s.p, s.ng, -ray.dir, !scene_->is_diffuse(*s.material)));
            float* px = out + channels * (size_t(y) * w + x);
            px[0] = e.mean.r;
            px[1] = e.mean.g;
            px[2] = e.mean.b;
            if (channels == 4) px[3] = e.reliable ? 1.f : 0.f;
        }
}

void RenderSession::data_pass(DataPass p, float* out) const {
    const uint32_t w = film_.width(), h = film_.height();
    if (kDataPassSource[int(p)] != PassSource::Session) {
        std::vector<uint32_t> samples(size_t(w) * h);
        film_.sample_counts(samples.data());
        data_film_.resolve(p, samples.data(), out);
        return;
    }
    if (!data_film_.has(p))
        throw std::invalid_argument(std::string("data pass '") + kDataPassNames[int(p)] + "' was not enabled");
    if (p == DataPass::AdrrsAdjoint) return cached_adjoint(out, 3);
    // DataPass::AdrrsPixelEstimate: the I the decisions read (0 before training made one, and outside
    // the learned modes).
    std::lock_guard<std::mutex> lock(cache_mutex_);
    for (uint32_t y = 0; y < h; ++y)
        for (uint32_t x = 0; x < w; ++x)
            out[size_t(y) * w + x] = pixel_estimate_.valid() ? pixel_estimate_.at(x, y) : 0.f;
}

}  // namespace adrrs
