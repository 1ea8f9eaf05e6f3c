// liquepipe — wall time for progress lines, ETAs and the wall_time columns
// (never for decisions that change results).
#pragma once

#include <chrono>

namespace liquepipe
{

using Clock = std::chrono::steady_clock;

/// Seconds of wall time since `t`.
inline double seconds_since(Clock::time_point t)
{
  return std::chrono::duration<double>(Clock::now() - t).count();
}

} // namespace liquepipe
