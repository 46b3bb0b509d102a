#include "core/link/link_mac.hpp"

#include <algorithm>
#include <cstring>

#include <openssl/core_names.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/kdf.h>
#include <openssl/params.h>

#include "core/base/error.hpp"
#include "core/base/wire_bytes.hpp"
#include "core/link/link_key.hpp"

namespace terrascope {
namespace {

constexpr std::string_view kProtocol = "TSL2";
constexpr std::string_view kSalt = "terrascope link v2";

std::vector<std::uint8_t> hkdf(std::span<const std::uint8_t> key, std::span<const std::byte> info) {
  return hkdf_sha256(key, as_bytes_of(kSalt), info, 32);
}

std::vector<std::byte> info_of(std::string_view label, LinkDirection direction, std::span<const std::byte> material) {
  std::vector<std::byte> info(label.size() + 1 + material.size());
  std::memcpy(info.data(), label.data(), label.size());
  info[label.size()] = static_cast<std::byte>(direction);
  if (!material.empty()) std::memcpy(info.data() + label.size() + 1, material.data(), material.size());
  return info;
}

}  // namespace

std::vector<std::uint8_t> hkdf_sha256(std::span<const std::uint8_t> key, std::span<const std::byte> salt,
                                      std::span<const std::byte> info, std::size_t bytes) {
  EVP_KDF* kdf = EVP_KDF_fetch(nullptr, "HKDF", nullptr);
  if (kdf == nullptr) throw Error("OpenSSL has no HKDF");
  EVP_KDF_CTX* ctx = EVP_KDF_CTX_new(kdf);
  EVP_KDF_free(kdf);
  if (ctx == nullptr) throw Error("OpenSSL: no HKDF context");
  char digest[] = "SHA256";
  const OSSL_PARAM params[] = {
      OSSL_PARAM_construct_utf8_string(OSSL_KDF_PARAM_DIGEST, digest, 0),
      OSSL_PARAM_construct_octet_string(OSSL_KDF_PARAM_KEY, const_cast<std::uint8_t*>(key.data()), key.size()),
      OSSL_PARAM_construct_octet_string(OSSL_KDF_PARAM_SALT, const_cast<std::byte*>(salt.data()), salt.size()),
      OSSL_PARAM_construct_octet_string(OSSL_KDF_PARAM_INFO, const_cast<std::byte*>(info.data()), info.size()),
      OSSL_PARAM_construct_end()};
  std::vector<std::uint8_t> out(bytes);
  const int ok = EVP_KDF_derive(ctx, out.data(), out.size(), params);
  EVP_KDF_CTX_free(ctx);
  if (ok != 1) throw Error("OpenSSL: HKDF failed");
  return out;
}

std::string_view to_string(LinkDirection direction) {
  return direction == LinkDirection::kRobotToOperator ? "robot → operator" : "operator → robot";
}

std::span<const std::byte> as_bytes_of(std::string_view text) {
  return {reinterpret_cast<const std::byte*>(text.data()), text.size()};
}

struct LinkMac::State {
  EVP_MAC_CTX* ctx = nullptr;
  ~State() { EVP_MAC_CTX_free(ctx); }
};

LinkMac::LinkMac(std::span<const std::uint8_t> link_key, LinkDirection direction, std::string_view robot_name)
    : direction_(direction), robot_(robot_name) {
  if (link_key.size() < kMinLinkKeyBytes) {
    throw ConfigError("the link key is " + std::to_string(link_key.size()) + " bytes: at least " +
                      std::to_string(kMinLinkKeyBytes) + " are needed");
  }
  if (robot_.empty()) throw ConfigError("the link's robot has no name");
  key_ = hkdf(link_key, info_of("direction", direction, {}));
  start();
}

LinkMac::LinkMac(Derived, std::vector<std::uint8_t> key, LinkDirection direction, std::string robot)
    : key_(std::move(key)), direction_(direction), robot_(std::move(robot)) {
  start();
}

LinkMac::~LinkMac() = default;
LinkMac::LinkMac(LinkMac&&) noexcept = default;
LinkMac& LinkMac::operator=(LinkMac&&) noexcept = default;
LinkMac::LinkMac(const LinkMac& other) : LinkMac(Derived{}, other.key_, other.direction_, other.robot_) {}
LinkMac& LinkMac::operator=(const LinkMac& other) {
  if (this != &other) *this = LinkMac(other);
  return *this;
}

void LinkMac::start() {
  EVP_MAC* mac = EVP_MAC_fetch(nullptr, "HMAC", nullptr);
  if (mac == nullptr) throw Error("OpenSSL has no HMAC");
  state_ = std::make_unique<State>();
  state_->ctx = EVP_MAC_CTX_new(mac);
  EVP_MAC_free(mac);
  char digest[] = "SHA256";
  const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, digest, 0),
                               OSSL_PARAM_construct_end()};
  if (state_->ctx == nullptr || EVP_MAC_init(state_->ctx, key_.data(), key_.size(), params) != 1) {
    throw Error("OpenSSL: HMAC-SHA256 cannot be keyed");
  }
  // The context: protocol, direction, the robot's name (length first, so no two contexts concatenate alike).
  std::array<std::byte, 7> head{};
  std::memcpy(head.data(), kProtocol.data(), kProtocol.size());
  head[4] = static_cast<std::byte>(direction_);
  wire::put(head.data() + 5, static_cast<std::uint16_t>(std::min<std::size_t>(robot_.size(), 65535)));
  EVP_MAC_update(state_->ctx, reinterpret_cast<const unsigned char*>(head.data()), head.size());
  EVP_MAC_update(state_->ctx, reinterpret_cast<const unsigned char*>(robot_.data()), robot_.size());
}

LinkTag LinkMac::tag(std::initializer_list<std::span<const std::byte>> parts) const {
  EVP_MAC_CTX* ctx = EVP_MAC_CTX_dup(state_->ctx);
  if (ctx == nullptr) throw Error("OpenSSL: no HMAC context");
  for (const auto& p : parts) EVP_MAC_update(ctx, reinterpret_cast<const unsigned char*>(p.data()), p.size());
  LinkTag out{};
  std::size_t n = 0;
  const int ok = EVP_MAC_final(ctx, out.data(), &n, out.size());
  EVP_MAC_CTX_free(ctx);
  if (ok != 1 || n != out.size()) throw Error("OpenSSL: HMAC-SHA256 failed");
  return out;
}

bool LinkMac::verify(std::initializer_list<std::span<const std::byte>> parts, std::span<const std::byte> tag) const {
  if (tag.size() != kLinkTagBytes) return false;
  const LinkTag expected = this->tag(parts);
  return CRYPTO_memcmp(expected.data(), tag.data(), expected.size()) == 0;
}

LinkMac LinkMac::session(std::string_view label, std::span<const std::byte> material) const {
  return LinkMac(Derived{}, hkdf(key_, info_of(label, direction_, material)), direction_, robot_);
}

}  // namespace terrascope
