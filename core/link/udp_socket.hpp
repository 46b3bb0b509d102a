#pragma once
// A UDP socket (POSIX) for the robot link: bound to a local address and port, it receives
// datagrams with a timeout and sends to any address. Errors are IoErrors naming the address
// and the system's reason.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace terrascope {

struct Endpoint {
  std::string host = "127.0.0.1";  // a dotted IPv4 address, or a name resolved at use
  std::uint16_t port = 0;
  std::string text() const { return host + ":" + std::to_string(port); }
};

class UdpSocket {
 public:
  // Bound to `local` (host "0.0.0.0" for every interface; port 0 picks a free one). The
  // kernel's receive buffer is raised towards `receive_buffer_bytes` (capped by
  // net.core.rmem_max; receive_buffer_bytes() says what was granted).
  explicit UdpSocket(const Endpoint& local, std::size_t receive_buffer_bytes = 4U << 20);
  // Unbound, for sending only.
  UdpSocket();
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  // The size of the datagram received into `buffer` (a longer one is cut to its size), or
  // nothing when none came within `timeout`.
  std::optional<std::size_t> receive(std::span<std::byte> buffer, std::chrono::milliseconds timeout);
  // False when the kernel refused it for want of buffer space (the link is saturated);
  // throws IoError on other errors.
  bool send_to(const Endpoint& to, std::span<const std::byte> datagram);

  std::uint16_t local_port() const;
  std::size_t receive_buffer_bytes() const;

 private:
  int fd_ = -1;
  std::string name_;
};

}  // namespace terrascope
