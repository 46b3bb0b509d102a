#include "core/odometry/navigated_source.hpp"

#include <algorithm>
#include <cstdio>

#include "core/base/error.hpp"

namespace terrascope::odometry {

NavigatedSource::NavigatedSource(BatchSource& inner, NavigationMode mode, const NavigatorConfig& config)
    : inner_(inner), requested_(mode), config_(config) {}

bool NavigatedSource::has_fix(const SensorBatch& b) {
  const auto fix = [](const NavSample& n) { return (n.content & nav_content::kHorizontal) != 0; };
  return std::any_of(b.nav.begin(), b.nav.end(), fix) || std::any_of(b.nav_ahead.begin(), b.nav_ahead.end(), fix);
}

std::optional<NavSample> NavigatedSource::first_fix_ahead() {
  // A log (all of it there: size() is final) is read ahead up to 10 s for its first fix; a live
  // source's future is unknown.
  const std::size_t n = inner_.size();
  if (n < 2) return std::nullopt;
  const std::int64_t until = inner_.stamp_ns(0) + 10'000'000'000;
  for (std::size_t k = 1; k < n && inner_.stamp_ns(k) <= until; ++k) {
    SensorBatch b = inner_.read(k);
    degrade(b);
    for (const NavSample& s : b.nav) {
      if ((s.content & nav_content::kHorizontal) != 0) return s;
    }
  }
  return std::nullopt;
}

void NavigatedSource::degrade(SensorBatch& batch) {
  if (config_.gnss_from_ins.rate_hz <= 0.0) return;
  if (ins_period_ns_ == 0) ins_period_ns_ = median_spacing_ns(batch.nav.size() >= 2 ? batch.nav : batch.nav_ahead);
  degrade_to_gnss(batch.nav, config_.gnss_from_ins, ins_period_ns_);
  degrade_to_gnss(batch.nav_ahead, config_.gnss_from_ins, ins_period_ns_);
}

NavigationMode NavigatedSource::resolve_for(const SensorBatch& first, std::string& missing) const {
  missing.clear();
  // Whatever the first batch holds, an INS turned into fixes is GNSS: auto fuses it.
  if (requested_ == NavigationMode::kAuto && config_.gnss_from_ins.rate_hz > 0.0) return NavigationMode::kFused;
  std::vector<NavSample> samples = first.nav;
  samples.insert(samples.end(), first.nav_ahead.begin(), first.nav_ahead.end());
  const NavigationMode m = resolve_navigation(requested_, survey_navigation(samples), missing);
  if (!missing.empty()) missing = "--navigation " + std::string(to_string(requested_)) + ": " + missing;
  return m;
}

std::string NavigatedSource::missing_navigation() {
  if (inner_.size() == 0 || requested_ == NavigationMode::kAuto || requested_ == NavigationMode::kLidar) return {};
  SensorBatch first = inner_.read(0);
  degrade(first);
  std::string missing;
  resolve_for(first, missing);
  return missing;
}

std::string NavigatedSource::summary() const {
  if (!navigator_) return {};
  const NavigatorCounts c = navigator_->counts();
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "navigation: %s; odometry: %zu sweeps, %zu registered (%zu degenerate), %zu with too few points, "
                "%zu failed, %zu out of time order\n",
                std::string(to_string(mode())).c_str(), c.sweeps, c.registered, c.degenerate, c.too_few_points,
                c.failed, c.time_not_increasing);
  std::string out = buf;
  if (mode() == NavigationMode::kFused) {
    const FusionCounts f = navigator_->fusion_counts();
    std::snprintf(buf, sizeof buf, "fusion: %zu fixes, %zu accepted, %zu rejected, %zu resyncs; %zu attitudes\n",
                  f.fixes, f.fixes_accepted, f.fixes_rejected, f.resyncs, f.attitudes);
    out += buf;
  }
  return out;
}

void NavigatedSource::resolve(const SensorBatch& first) {
  std::string missing;
  const NavigationMode m = resolve_for(first, missing);
  if (!missing.empty()) throw ConfigError(missing);
  resolved_ = m;
  if (m != NavigationMode::kIns) {
    NavigatorConfig c = config_;
    c.mode = m;
    // Fused, a first batch without a fix takes its origin from the first fix ahead (a log's).
    if (m == NavigationMode::kFused && !has_fix(first)) c.anchor_hint = first_fix_ahead();
    navigator_.emplace(c);
  }
}

void NavigatedSource::place(SensorBatch& batch, std::size_t i) {
  degrade(batch);
  if (!resolved_) resolve(batch);
  if (*resolved_ == NavigationMode::kIns) return;
  if (i < kept_.size()) {
    batch.nav = kept_[i].nav;
    batch.nav_ahead.clear();
    batch.placement = kept_[i].placement;
    return;
  }
  navigator_->navigate(batch);
  kept_.resize(i);  // batches a live source skipped keep no poses
  kept_.push_back(Kept{batch.nav, batch.placement});
}

SensorBatch NavigatedSource::read(std::size_t i) {
  // The odometry runs in order: the batches before i that it has not placed yet go through it
  // first.
  if (!resolved_ && i > 0) {
    SensorBatch first = inner_.read(0);
    place(first, 0);
  }
  while (resolved_ && *resolved_ != NavigationMode::kIns && kept_.size() < i) {
    const std::size_t k = kept_.size();
    SensorBatch earlier = inner_.read(k);
    place(earlier, k);
  }
  SensorBatch batch = inner_.read(i);
  place(batch, i);
  return batch;
}

std::optional<SensorBatch> NavigatedSource::next(std::size_t i) {
  std::optional<SensorBatch> batch = inner_.next(i);
  if (batch) place(*batch, i);
  return batch;
}

}  // namespace terrascope::odometry
