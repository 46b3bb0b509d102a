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

// Where a datagram came from: an IPv4 address (network byte order) and port.
struct UdpSender {
  std::uint32_t ipv4 = 0;
  std::uint16_t port = 0;
  std::string text() const;
  bool same_host(const UdpSender& other) const { return ipv4 == other.ipv4; }
};
// The address a host name or dotted address stands for (IoError when it resolves to none).
UdpSender sender_of(const Endpoint& endpoint);
// The local address the system would send to `host` from: the interface that faces it
// (127.0.0.1 for a robot on loopback). IoError when there is no route.
std::string local_address_towards(const std::string& host);

class UdpSocket {
 public:
  // Bound to `local` (host "0.0.0.0" for every interface; port 0 picks a free one), exclusively:
  // no SO_REUSEADDR or SO_REUSEPORT, so no other socket can bind the same port and take a share
  // of its datagrams (IoError naming the port while another holds it). The kernel's receive
  // buffer is raised towards `receive_buffer_bytes` (capped by net.core.rmem_max;
  // receive_buffer_bytes() says what was granted).
  explicit UdpSocket(const Endpoint& local, std::size_t receive_buffer_bytes = 4U << 20);
  // Unbound, for sending only.
  UdpSocket();
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  // The size of the datagram received into `buffer` (a longer one is cut to its size), or
  // nothing when none came within `timeout`. `from`, when given, is where it came from.
  std::optional<std::size_t> receive(std::span<std::byte> buffer, std::chrono::milliseconds timeout,
                                     UdpSender* from = nullptr);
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
