#pragma once
// The robot link's message authentication (docs/link-security.md): HMAC-SHA256 under a key of one
// direction (robot → operator or operator → robot), derived from the pre-shared link key by
// HKDF-SHA256, and over a context that names the protocol, the direction and the robot. A tag made
// for one robot, or for the other direction, does not verify for another. A LinkMac also derives
// the keys of one session (the stream's, from both ends' nonces).

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace terrascope {

enum class LinkDirection : std::uint8_t { kRobotToOperator = 1, kOperatorToRobot = 2 };
std::string_view to_string(LinkDirection direction);

inline constexpr std::size_t kLinkTagBytes = 32;
using LinkTag = std::array<std::uint8_t, kLinkTagBytes>;

class LinkMac {
 public:
  // ConfigError for a key shorter than kMinLinkKeyBytes or an empty robot name.
  LinkMac(std::span<const std::uint8_t> link_key, LinkDirection direction, std::string_view robot_name);
  ~LinkMac();
  LinkMac(LinkMac&&) noexcept;
  LinkMac& operator=(LinkMac&&) noexcept;
  LinkMac(const LinkMac& other);
  LinkMac& operator=(const LinkMac& other);

  // The tag of the parts, one after the other (the context before them). Safe from any thread.
  LinkTag tag(std::initializer_list<std::span<const std::byte>> parts) const;
  // Compares in constant time; a tag of another length never verifies.
  bool verify(std::initializer_list<std::span<const std::byte>> parts, std::span<const std::byte> tag) const;

  // The key of one session of this direction: HKDF of this direction's key with `label` and the
  // session's public `material` (the nonces and epochs both ends chose), same robot, same direction.
  LinkMac session(std::string_view label, std::span<const std::byte> material) const;

  LinkDirection direction() const { return direction_; }
  const std::string& robot() const { return robot_; }

 private:
  struct Derived {};  // the key given is derived already
  LinkMac(Derived, std::vector<std::uint8_t> key, LinkDirection direction, std::string robot);
  void start();  // keys the MAC state and feeds it the context

  std::vector<std::uint8_t> key_;  // this direction's (or session's) derived key
  LinkDirection direction_;
  std::string robot_;
  struct State;
  std::unique_ptr<State> state_;  // keyed, context fed: copied for each tag
};

std::span<const std::byte> as_bytes_of(std::string_view text);

// HKDF-SHA256 (RFC 5869), extract and expand: `bytes` of output key material (at most 8160).
std::vector<std::uint8_t> hkdf_sha256(std::span<const std::uint8_t> key, std::span<const std::byte> salt,
                                      std::span<const std::byte> info, std::size_t bytes);

}  // namespace terrascope
