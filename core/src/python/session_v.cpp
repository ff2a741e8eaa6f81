// adrrs_core.RenderSession (start / poll / cancel / wait, image, statistics) and TrainedAdjoint.
#include "convert.h"

#include "../ray_benchmark.h"

namespace adrrs::python {

void bind_session(nb::module_& m) {
    nb::class_<TrainedAdjoint>(m, "TrainedAdjoint",
                               "What an adrrs render's training learned (radiance cache and pixel estimate), "
                               "for RenderSession(..., prior=...): reused when only the weight window changed.")
        .def_prop_ro("training_samples", [](const TrainedAdjoint& t) { return t.training_samples; })
        .def(
            "mismatch",
            [](const TrainedAdjoint& t, const Scene& scene, const Camera& camera, const RenderSettings& settings) {
                return t.mismatch(scene.compile().get(), camera, settings);
            },
            "Empty when this training serves a render of (scene, camera, settings); else why not.");

    // ---- Render session ----
    nb::class_<RenderSession>(m, "RenderSession")
        .def(
            "__init__",
            [](RenderSession* self, const Scene& scene, const Camera& camera, const RenderSettings& settings,
               std::shared_ptr<const TrainedAdjoint> prior) {
                std::shared_ptr<const CompiledScene> compiled;
                {
                    nb::gil_scoped_release release;
                    compiled = scene.compile();
                }
                new (self) RenderSession(std::move(compiled), camera, settings, std::move(prior));
            },
            nb::arg("scene"), nb::arg("camera"), nb::arg("settings"), nb::arg("prior") = nb::none(),
            "prior: a TrainedAdjoint from an earlier session's trained(); its cache is used and training skipped "
            "when the scene (the same Scene object, unchanged), camera and settings other than the weight "
            "window match, else it is ignored (stats()['skipped'] and prior_mismatch say why).")
        .def("trained", &RenderSession::trained,
             "This render's training once it ended (or the prior it reused); None before, outside adrrs mode, "
             "or when cancelled while training.")
        .def("start", &RenderSession::start)
        .def("cancel", &RenderSession::cancel)
        .def(
            "wait",
            [](RenderSession& s, std::optional<double> timeout) {
                nb::gil_scoped_release release;
                return s.wait(timeout ? *timeout : -1.0);
            },
            nb::arg("timeout") = nb::none(), "Block (GIL released) until done or timeout; True when finished.")
        .def_prop_ro("finished", &RenderSession::finished)
        .def_prop_ro("progress", &RenderSession::progress)
        .def(
            "image",
            [](const RenderSession& s) {
                const Film& f = s.film();
                std::vector<float> img(size_t(f.width()) * f.height() * 4);
                f.resolve(img.data());
                return to_numpy(std::move(img), {f.height(), f.width(), 4});
            },
            "Current mean RGBA as float32 (H, W, 4), rows top to bottom.")
        .def(
            "cache_image",
            [](const RenderSession& s) {
                const Film& f = s.film();
                std::vector<float> img(size_t(f.width()) * f.height() * 4);
                {
                    nb::gil_scoped_release release;
                    s.cache_image(img.data());
                }
                return to_numpy(std::move(img), {f.height(), f.width(), 4});
            },
            "Debug view (adrrs): cached L_r at each pixel's primary hit in RGB, 1 in alpha where reliable.")
        .def(
            "data_pass",
            [](const RenderSession& s, const std::string& name) {
                int found = -1;
                for (int p = 0; p < kDataPassCount; ++p)
                    if (name == kDataPassNames[p]) found = p;
                if (found < 0) throw std::invalid_argument("data_pass: unknown pass '" + name + "'");
                const Film& f = s.film();
                const size_t channels = size_t(kDataPassChannels[found]);
                std::vector<float> out(size_t(f.width()) * f.height() * channels);
                {
                    nb::gil_scoped_release release;
                    s.data_pass(DataPass(found), out.data());
                }
                return to_numpy(std::move(out), {f.height(), f.width(), channels});
            },
            nb::arg("name"),
            "A data pass as float32 (H, W, channels), rows top to bottom (it must be in settings.data_passes). "
            "depth and position: the first sample's hit (depth along the view axis, 1e10 where nothing is "
            "hit); normal, denoising_albedo and denoising_normal: means over the pixel's samples; the adrrs_* "
            "views: see data_passes.h.")
        .def("sample_counts",
             [](const RenderSession& s) {
                 const Film& f = s.film();
                 std::vector<uint32_t> n(size_t(f.width()) * f.height());
                 f.sample_counts(n.data());
                 return to_numpy(std::move(n), {f.height(), f.width()});
             })
        .def("stats",
             [](const RenderSession& s) {
                 const RenderStats st = s.stats();
                 const PathCounters& c = st.counters;
                 nb::dict d;
                 d["samples_per_pixel"] = st.samples_per_pixel;
                 d["seconds"] = st.seconds;
                 d["rays_per_second"] = st.seconds > 0.0 ? double(c.rays) / st.seconds : 0.0;
                 d["threads"] = st.threads;
                 d["cancelled"] = st.cancelled;
                 d["time_limit_reached"] = st.time_limit_reached;
                 d["passes_done"] = st.passes_done;
                 d["training"] = st.training;
                 nb::dict a;
                 a["training_samples"] = st.training_samples;
                 a["training_seconds"] = st.training_seconds;
                 a["training_passes"] = st.training_passes;
                 a["pixel_estimate_samples"] = st.pixel_estimate_samples;
                 a["cache_cells"] = st.cache_cells;
                 a["cache_bytes"] = st.cache_bytes;
                 a["cache_reliable_share"] = st.cache_reliable_share;
                 a["cache_levels"] = st.cache_levels;
                 a["cache_cells_dropped"] = st.cache_cells_dropped;
                 a["image_relative_variance"] = st.image_relative_variance;
                 a["image_cost"] = st.image_cost;
                 a["ears_image_factor"] = st.ears_image_factor;
#define ADRRS_EXPORT_COUNTER(type, field, initial, combine, group, key) (group[0] ? a : d)[key] = c.field;
                 ADRRS_PATH_COUNTERS(ADRRS_EXPORT_COUNTER)
#undef ADRRS_EXPORT_COUNTER
                 d["adrrs"] = a;
                 nb::dict g;  // path guiding: what the field holds (zeros without guiding)
                 g["leaves"] = st.guiding_leaves;
                 g["bytes"] = st.guiding_bytes;
                 g["records"] = st.guiding_records;
                 g["learned_fractions"] = st.guiding_fraction_sides;
                 g["mean_fraction"] = st.guiding_fraction_mean;
                 g["guided_share"] = c.scattered ? double(c.guided_samples) / double(c.scattered) : 0.0;
                 g["learning_seconds"] = st.guiding_learning_seconds;
                 g["learning_samples"] = st.guiding_learning_samples;
                 d["guiding"] = g;
                 nb::dict ad;  // adaptive sampling (min_samples 0: off)
                 ad["min_samples"] = st.adaptive_min_samples;
                 ad["active_share"] = st.adaptive_active_share;
                 ad["mean_samples"] = st.mean_samples;
                 d["adaptive"] = ad;
                 nb::list skipped;
                 for (const std::string& why : s.skipped()) skipped.append(why);
                 d["skipped"] = skipped;
                 d["reused_training"] = s.reused_training();
                 d["prior_mismatch"] = s.prior_mismatch();
                 d["scene"] = counts_dict(s.scene().counts());
                 return d;
             })
        .def(
            "time_recorded_rays",
            [](const RenderSession& s, uint32_t threads, bool packets) {
                const RayRecorder* r = s.recorder();
                if (!r) throw nb::value_error("this render did not record rays (set settings.record_rays)");
                if (!s.finished()) throw nb::value_error("wait for the render to finish first");
                nb::gil_scoped_release release;
                const size_t n = r->size();
                return std::make_tuple(n, time_raw_queries(s.scene().accel(), r->rays(), n, threads, packets));
            },
            nb::arg("threads"), nb::arg("packets") = false,
            "Replay the recorded rays through Embree alone, one call per ray or (packets) 8 at a time; returns "
            "(ray count, seconds).");
}

}  // namespace adrrs::python
