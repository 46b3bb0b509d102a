#include "core/pipeline/run_summary.hpp"

#include <cstdio>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/base/median.hpp"

namespace terrascope {
namespace {

double fraction(std::uint64_t part, std::uint64_t whole) {
  return whole == 0 ? 0.0 : static_cast<double>(part) / static_cast<double>(whole);
}

}  // namespace

double RunSummary::redundant_fraction() const {
  return fraction(redundant_points, redundant_points + voxels_registered);
}

double RunSummary::registration_ms_median() const {
  std::vector<double> ms;
  ms.reserve(batches.size());
  for (const BatchLine& b : batches) ms.push_back(b.registration_ms);
  return median(std::move(ms));
}

void RunSummary::add(const BatchRegistration& r, std::int64_t first_stamp_ns) {
  ++frames;
  points_sensed += r.points_sensed;
  voxels_registered += r.counters.new_voxels;
  redundant_points += r.counters.redundant;
  points_outside_window += r.counters.points_outside;
  points_without_pose += r.points_without_pose;
  window_shifts += r.counters.shifts;
  batches_rejected += r.rejected ? 1U : 0U;
  points_rejected += r.points_rejected;
  batches.push_back({r.index, static_cast<double>(r.stamp_ns - first_stamp_ns) * 1e-9, r.points_sensed,
                     r.counters.new_voxels,
                     fraction(r.counters.redundant, r.counters.redundant + r.counters.new_voxels), r.elapsed_ms});
}

std::string RunSummary::to_json() const {
  nlohmann::json j;
  j["source"] = source;
  j["frames"] = frames;
  j["points_sensed"] = points_sensed;
  j["voxels_registered"] = voxels_registered;
  j["redundant_points"] = redundant_points;
  j["redundant_fraction"] = redundant_fraction();
  j["points_outside_window"] = points_outside_window;
  j["points_without_pose"] = points_without_pose;
  j["window_shifts"] = window_shifts;
  j["batches_rejected"] = batches_rejected;
  j["points_rejected"] = points_rejected;
  j["warnings"] = warnings;
  j["duration_s"] = duration_s();
  j["registration_ms_median"] = registration_ms_median();
  auto& arr = j["batches"] = nlohmann::json::array();
  for (const BatchLine& b : batches) {
    arr.push_back({{"index", b.index},
                   {"time_s", b.time_s},
                   {"points_sensed", b.points_sensed},
                   {"new_voxels", b.new_voxels},
                   {"redundant_fraction", b.redundant_fraction},
                   {"registration_ms", b.registration_ms}});
  }
  return j.dump(2);
}

std::string format_batch_line(const BatchLine& b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "batch %5zu  t=%8.3f s  points %7zu  new voxels %7zu  redundant %5.1f %%  %7.3f ms",
                b.index, b.time_s, b.points_sensed, b.new_voxels, 100.0 * b.redundant_fraction, b.registration_ms);
  return buf;
}

std::string RunSummary::to_text() const {
  char buf[768];
  std::snprintf(buf, sizeof buf,
                "source             %s\n"
                "frames             %zu (%.2f s)\n"
                "points sensed      %llu\n"
                "voxels registered  %llu\n"
                "redundant          %.2f %% of the points inside the window\n"
                "outside window     %llu points\n"
                "without pose       %llu points\n"
                "window shifts      %llu\n"
                "rejected           %zu batches (%llu points) by the pose sanity check\n"
                "warnings           %zu\n"
                "registration       %.3f ms median per batch\n",
                source.c_str(), frames, duration_s(), static_cast<unsigned long long>(points_sensed),
                static_cast<unsigned long long>(voxels_registered), 100.0 * redundant_fraction(),
                static_cast<unsigned long long>(points_outside_window),
                static_cast<unsigned long long>(points_without_pose), static_cast<unsigned long long>(window_shifts),
                batches_rejected, static_cast<unsigned long long>(points_rejected), warnings, registration_ms_median());
  return buf;
}

}  // namespace terrascope
