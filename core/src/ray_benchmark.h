// Raw Embree throughput on a recorded set of queries, for the "tracer rays/s vs raw rtcIntersect1" ratio.
#pragma once

#include <vector>

#include "embree_adapter.h"
#include "path_tracer.h"

namespace adrrs {

// Replays `rays` (closest-hit or shadow, as recorded) on `threads` threads; returns seconds taken.
double time_raw_queries(const Accelerator& accel, const std::vector<RayRecorder::Ray>& rays, size_t count,
                        uint32_t threads);

}  // namespace adrrs
