// output/render_stats.h - a render's figures as JSON (`hbig render --stats`):
// the job's options, scene counts, per-phase times, lookup sizes and build
// phases, and counters per shading point. Keys are stable: scripts read them.
#pragma once

#include "render/session.h"

#include <nlohmann/json.hpp>

namespace hbig {

/// Everything but the output's name and the write time, which the caller adds
/// ("output", time_ms.write, and time_ms.total when it includes the write).
nlohmann::json render_stats(const RenderJob& job, const RenderResult& result);

}  // namespace hbig
