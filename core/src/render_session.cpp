#include "render_session.h"

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace adrrs {

namespace {
constexpr uint32_t kTileSize = 16;
constexpr uint32_t kMaxPassSamples = 16;
}  // namespace

RenderSession::RenderSession(std::shared_ptr<const CompiledScene> scene, Camera camera, RenderSettings settings)
    : scene_(std::move(scene)),
      camera_((camera.validate(), camera)),
      settings_((settings.validate(), settings)),
      filter_(settings_.filter, settings_.filter_width),
      film_(camera_.image_width(), camera_.image_height()),
      recorder_(settings_.record_rays ? std::make_unique<RayRecorder>(settings_.record_rays) : nullptr),
      tracer_(*scene_, settings_, recorder_.get()) {}

RenderSession::~RenderSession() {
    cancel();
    if (coordinator_.joinable()) coordinator_.join();
}

void RenderSession::start() {
    if (started_.exchange(true)) throw std::runtime_error("this render session was already started");
    thread_count_ = settings_.threads ? settings_.threads : std::max(1u, std::thread::hardware_concurrency());
    start_time_ = std::chrono::steady_clock::now();
    coordinator_ = std::thread([this] { run(); });
}

void RenderSession::cancel() { cancel_.store(true); }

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
    std::lock_guard<std::mutex> lock(mutex_);
    RenderStats s;
    s.samples_per_pixel = completed_spp_.load();
    s.paths = counters_.paths;
    s.rays = counters_.rays;
    s.shadow_rays = counters_.shadow_rays;
    s.nonfinite_samples = counters_.nonfinite_samples;
    s.seconds = finished_.load()
                    ? seconds_
                    : (started_.load() ? std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time_).count()
                                       : 0.0);
    s.threads = thread_count_;
    s.cancelled = cancel_.load();
    return s;
}

void RenderSession::run() {
    std::string error;
    try {
        uint32_t first = 0, pass = 1;
        while (first < settings_.samples && !cancel_.load()) {
            const uint32_t end = std::min(settings_.samples, first + pass);
            render_pass(first, end, thread_count_);
            if (!cancel_.load()) completed_spp_.store(end);
            first = end;
            if (first > 1) pass = std::min(kMaxPassSamples, pass * 2);
        }
    } catch (const std::exception& e) {
        error = e.what();
    } catch (...) {
        error = "unknown error in the render thread";
    }
    std::lock_guard<std::mutex> lock(mutex_);
    error_ = error;
    seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time_).count();
    finished_.store(true);
    finished_cv_.notify_all();
}

void RenderSession::render_pass(uint32_t first_sample, uint32_t end_sample, uint32_t thread_count) {
    std::atomic<uint32_t> next_tile{0};
    std::vector<PathCounters> per_thread(thread_count);
    std::vector<std::string> errors(thread_count);
    auto worker = [&](uint32_t t) {
        try {
            PathCounters local;  // on this thread's stack: counters in a shared vector would false-share
            render_tiles(first_sample, end_sample, next_tile, local);
            per_thread[t] = local;
        } catch (const std::exception& e) {
            errors[t] = e.what();
            cancel_.store(true);
        }
    };
    std::vector<std::thread> threads;
    threads.reserve(thread_count);
    for (uint32_t t = 1; t < thread_count; ++t) threads.emplace_back(worker, t);
    worker(0);
    for (std::thread& th : threads) th.join();

    std::lock_guard<std::mutex> lock(mutex_);
    for (const PathCounters& c : per_thread) counters_ += c;
    for (const std::string& e : errors)
        if (!e.empty()) throw std::runtime_error(e);
}

void RenderSession::render_tiles(uint32_t first_sample, uint32_t end_sample, std::atomic<uint32_t>& next_tile,
                                 PathCounters& counters) {
    const uint32_t w = film_.width(), h = film_.height();
    const uint32_t tiles_x = (w + kTileSize - 1) / kTileSize, tiles_y = (h + kTileSize - 1) / kTileSize;
    const uint32_t num_tiles = tiles_x * tiles_y;
    for (uint32_t tile = next_tile.fetch_add(1); tile < num_tiles; tile = next_tile.fetch_add(1)) {
        const uint32_t x0 = (tile % tiles_x) * kTileSize, y0 = (tile / tiles_x) * kTileSize;
        const uint32_t x1 = std::min(w, x0 + kTileSize), y1 = std::min(h, y0 + kTileSize);
        for (uint32_t y = y0; y < y1; ++y) {
            for (uint32_t x = x0; x < x1; ++x) {
                if (cancel_.load(std::memory_order_relaxed)) return;
                const uint32_t fx = camera_.border_x0 + x, fy = camera_.border_y0 + y;
                // Keyed on the full-frame pixel so a border render reproduces the same pixels.
                const uint64_t pixel = uint64_t(fy) * camera_.width + fx;
                for (uint32_t s = first_sample; s < end_sample; ++s) {
                    Rng rng = Rng::for_sample(settings_.seed, pixel, s);
                    const float jx = filter_.sample(rng.uniform()), jy = filter_.sample(rng.uniform());
                    const CameraRay ray = camera_.generate_ray(float(fx) + 0.5f + jx, float(fy) + 0.5f + jy);
                    const PathSample ps = tracer_.trace(ray, rng, counters);
                    film_.add(x, y, ps.radiance, ps.alpha);
                }
            }
            // Per row, not per pixel: a shared counter touched every few rays costs cache-line traffic.
            done_pixel_samples_.fetch_add(uint64_t(x1 - x0) * (end_sample - first_sample), std::memory_order_relaxed);
        }
    }
}

}  // namespace adrrs
