#include "core/base/error.hpp"

#include <algorithm>
#include <numeric>

namespace terrascope {

std::string_view to_string(WarningKind kind) {
  switch (kind) {
    case WarningKind::kNonFinitePoint: return "non-finite point";
    case WarningKind::kNonMonotonicTime: return "non-monotonic time";
    case WarningKind::kMissingFile: return "missing file";
    case WarningKind::kBadRecord: return "bad record";
    case WarningKind::kBadChecksum: return "bad checksum";
    case WarningKind::kTruncated: return "truncated";
    case WarningKind::kIgnoredPacket: return "ignored packet";
    case WarningKind::kPacketLoss: return "packet loss";
    case WarningKind::kUnusableImage: return "unusable image";
    case WarningKind::kCount: break;
  }
  return "unknown";
}

void Diagnostics::warn(WarningKind kind, std::string message) {
  ++counts_[index(kind)];
  if (kept_[index(kind)] < kMessagesKeptPerKind) {
    ++kept_[index(kind)];
    messages_.push_back(std::string(to_string(kind)) + ": " + std::move(message));
    kinds_.push_back(kind);
  }
}

void Diagnostics::merge(const Diagnostics& other) {
  for (std::size_t i = 0; i < counts_.size(); ++i) counts_[i] += other.counts_[i];
  for (std::size_t m = 0; m < other.messages_.size(); ++m) {
    const WarningKind kind = other.kinds_[m];
    if (kept_[index(kind)] >= kMessagesKeptPerKind) continue;
    ++kept_[index(kind)];
    messages_.push_back(other.messages_[m]);
    kinds_.push_back(kind);
  }
}

std::size_t Diagnostics::total() const {
  return std::accumulate(counts_.begin(), counts_.end(), std::size_t{0});
}

}  // namespace terrascope
