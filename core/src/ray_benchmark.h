// Raw Embree throughput on a recorded set of queries: the limits the tracer's rays/s is measured against.
#pragma once

#include <vector>

#include "embree_adapter.h"
#include "path_tracer.h"

namespace adrrs {

// Replays `rays` (closest-hit or shadow, as recorded) on `threads` threads; returns seconds taken.
// packets: closest-hit and shadow rays are each gathered, in recorded order, into packets of
// Accelerator::kPacketWidth (rtcIntersect8 / rtcOccluded8), as a tracer batching its rays would
// issue them; else one call per ray (rtcIntersect1 / rtcOccluded1).
double time_raw_queries(const Accelerator& accel, const std::vector<RayRecorder::Ray>& rays, size_t count,
                        uint32_t threads, bool packets = false);

}  // namespace adrrs
