#include "core/link/drive_command.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>

#include "core/base/error.hpp"
#include "core/base/wire_bytes.hpp"

namespace terrascope {
namespace {

constexpr std::array<std::uint8_t, 4> kMagic = {'T', 'S', 'D', 'C'};
constexpr std::uint8_t kVersion = 1;
constexpr std::size_t kSignedBytes = 32;  // everything before the MAC

std::array<std::uint8_t, 32> mac_of(std::span<const std::byte> body, std::span<const std::uint8_t> key) {
  std::array<std::uint8_t, 32> mac{};
  unsigned int length = 0;
  HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), reinterpret_cast<const unsigned char*>(body.data()),
       body.size(), mac.data(), &length);
  return mac;
}

}  // namespace

std::vector<std::uint8_t> make_command_key() {
  std::vector<std::uint8_t> key(32);
  if (RAND_bytes(key.data(), static_cast<int>(key.size())) != 1) throw Error("no random bytes for a command key");
  return key;
}

std::vector<std::uint8_t> read_command_key(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot read the command key");
  std::vector<std::uint8_t> key((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (key.empty()) throw ConfigError(path.string() + ": the command key file is empty");
  return key;
}

void write_command_key(const std::filesystem::path& path, std::span<const std::uint8_t> key) {
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(key.data()), static_cast<std::streamsize>(key.size()));
    if (!out) throw IoError(path.string() + ": cannot write the command key");
  }
  std::error_code ec;
  std::filesystem::permissions(path, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write,
                               std::filesystem::perm_options::replace, ec);
}

std::array<std::byte, kDriveCommandBytes> encode_drive_command(const DriveCommand& c, std::span<const std::uint8_t> key) {
  if (key.empty()) throw ConfigError("drive command: the pre-shared key is empty");
  std::array<std::byte, kDriveCommandBytes> out{};
  std::memcpy(out.data(), kMagic.data(), kMagic.size());
  out[4] = std::byte{kVersion};
  out[5] = std::byte{c.emergency_stop ? std::uint8_t{1} : std::uint8_t{0}};
  wire::put(out.data() + 8, c.sequence);
  wire::put(out.data() + 16, c.stamp_ns);
  wire::put(out.data() + 24, c.linear_mps);
  wire::put(out.data() + 28, c.angular_radps);
  const auto mac = mac_of(std::span(out).first(kSignedBytes), key);
  std::memcpy(out.data() + kSignedBytes, mac.data(), mac.size());
  return out;
}

CommandGate::CommandGate(std::vector<std::uint8_t> key, Clock clock, CommandGateConfig config)
    : key_(std::move(key)), clock_(std::move(clock)), config_(config) {
  if (key_.empty()) throw ConfigError("command gate: the pre-shared key is empty");
}

CommandVerdict CommandGate::accept(std::span<const std::byte> d) {
  if (d.size() != kDriveCommandBytes || std::memcmp(d.data(), kMagic.data(), kMagic.size()) != 0 ||
      d[4] != std::byte{kVersion}) {
    ++counts_.malformed;
    return CommandVerdict::kMalformed;
  }
  const auto mac = mac_of(d.first(kSignedBytes), key_);
  if (CRYPTO_memcmp(mac.data(), d.data() + kSignedBytes, mac.size()) != 0) {
    ++counts_.forged;
    return CommandVerdict::kForged;
  }
  DriveCommand c;
  c.emergency_stop = (std::to_integer<std::uint8_t>(d[5]) & 1U) != 0;
  c.sequence = wire::get<std::uint64_t>(d.data() + 8);
  c.stamp_ns = wire::get<std::int64_t>(d.data() + 16);
  c.linear_mps = wire::get<float>(d.data() + 24);
  c.angular_radps = wire::get<float>(d.data() + 28);
  if (!std::isfinite(c.linear_mps) || !std::isfinite(c.angular_radps)) {  // authentic, but nothing to drive by
    ++counts_.malformed;
    return CommandVerdict::kMalformed;
  }
  if (last_ && c.sequence == last_->sequence) {
    ++counts_.replayed;
    return CommandVerdict::kReplayed;
  }
  if (last_ && c.sequence < last_->sequence) {
    ++counts_.out_of_order;
    return CommandVerdict::kOutOfOrder;
  }
  const std::int64_t now = clock_();
  const std::int64_t age = now - c.stamp_ns;
  if (age > config_.max_age_ns || age < -config_.max_age_ns) {
    ++counts_.stale;
    return CommandVerdict::kStale;
  }
  last_ = c;
  last_valid_at_ns_ = now;
  ++counts_.accepted;
  return CommandVerdict::kAccepted;
}

std::optional<DriveCommand> CommandGate::current() const {
  if (!last_ || last_->emergency_stop) return std::nullopt;
  if (clock_() - last_valid_at_ns_ >= config_.dead_man_ns) return std::nullopt;
  return last_;
}

}  // namespace terrascope
