#pragma once
// One exception hierarchy for the whole project (docs/style.md §8) and the counted warnings that
// readers return when skipping bad input is the right thing to do.

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace terrascope {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file or directory could not be opened, read or written.
class IoError : public Error {
 public:
  using Error::Error;
};

// Input bytes or text did not parse. The message names the file and the line or byte offset.
class ParseError : public Error {
 public:
  using Error::Error;
};

// A calibration file is missing, incomplete or not a valid rigid transform.
class CalibrationError : public Error {
 public:
  using Error::Error;
};

// A configuration value is out of range.
class ConfigError : public Error {
 public:
  using Error::Error;
};

// A message of the robot link that does not prove the link key: a wrong tag, another robot, a
// session the receiver does not take.
class AuthError : public Error {
 public:
  using Error::Error;
};

enum class WarningKind : std::uint8_t {
  kNonFinitePoint,    // a NaN or infinite coordinate, the point is dropped
  kNonMonotonicTime,  // a timestamp that does not increase, the record is dropped
  kMissingFile,       // an expected per-frame file (an image) is absent
  kBadRecord,         // a record that does not parse, skipped
  kBadChecksum,       // a record whose checksum does not match its bytes, skipped
  kTruncated,         // a record, frame or file cut short; the part that is there is dropped
  kIgnoredPacket,     // a captured frame that is not ours (not UDP/IPv4, a fragment, another port)
  kPacketLoss,        // a gap in packet times longer than the sensor's packet period
  kUnusableImage,     // an image that is empty, of the wrong size, from an unknown camera or without a pose
  kCount
};

std::string_view to_string(WarningKind kind);

// Counted warnings: every warning is counted, the first few of each kind keep their message.
class Diagnostics {
 public:
  static constexpr std::size_t kMessagesKeptPerKind = 8;

  void warn(WarningKind kind, std::string message);
  // Adds the other's counts, and its messages while this keeps fewer than kMessagesKeptPerKind of
  // their kind: however often diagnostics are merged (a link's, once per frame), the messages kept
  // stay bounded.
  void merge(const Diagnostics& other);

  std::size_t count(WarningKind kind) const { return counts_[index(kind)]; }
  std::size_t total() const;
  const std::vector<std::string>& messages() const { return messages_; }

 private:
  static std::size_t index(WarningKind kind) { return static_cast<std::size_t>(kind); }

  std::array<std::size_t, static_cast<std::size_t>(WarningKind::kCount)> counts_{};
  std::array<std::size_t, static_cast<std::size_t>(WarningKind::kCount)> kept_{};  // messages of each kind
  std::vector<std::string> messages_;
  std::vector<WarningKind> kinds_;  // of each message
};

}  // namespace terrascope
