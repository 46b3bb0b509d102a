#include "core/link/udp_socket.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/base/error.hpp"
#include "core/link/socket_address.hpp"

namespace terrascope {

UdpSocket::UdpSocket() : fd_(::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0)), name_("udp") {
  if (fd_ < 0) throw IoError("udp socket: " + std::string(std::strerror(errno)));
}

UdpSocket::UdpSocket(const Endpoint& local, std::size_t receive_buffer_bytes) : UdpSocket() {
  name_ = "udp " + local.text();
  const int want = static_cast<int>(receive_buffer_bytes);
  ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &want, sizeof want);
  const sockaddr_in addr = ipv4_address(local);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    ::close(fd_);
    throw IoError(name_ + ": cannot bind: " + std::strerror(e) +
                  (e == EADDRINUSE ? " (another program holds the port)" : ""));
  }
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

std::string UdpSender::text() const {
  char name[INET_ADDRSTRLEN] = {};
  in_addr a{};
  a.s_addr = ipv4;
  ::inet_ntop(AF_INET, &a, name, sizeof name);
  return std::string(name) + ":" + std::to_string(port);
}

UdpSender sender_of(const Endpoint& endpoint) {
  const sockaddr_in addr = ipv4_address(endpoint);
  return {addr.sin_addr.s_addr, endpoint.port};
}

std::string local_address_towards(const std::string& host) {
  const sockaddr_in to = ipv4_address(Endpoint{host, 9});  // any port: nothing is sent
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw IoError("udp socket: " + std::string(std::strerror(errno)));
  sockaddr_in local{};
  socklen_t len = sizeof local;
  const bool ok = ::connect(fd, reinterpret_cast<const sockaddr*>(&to), sizeof to) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &len) == 0;
  const int e = errno;
  ::close(fd);
  if (!ok) throw IoError("no route to " + host + ": " + std::strerror(e));
  char name[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &local.sin_addr, name, sizeof name);
  return name;
}

std::optional<std::size_t> UdpSocket::receive(std::span<std::byte> buffer, std::chrono::milliseconds timeout,
                                              UdpSender* from) {
  pollfd p{fd_, POLLIN, 0};
  const int ready = ::poll(&p, 1, static_cast<int>(timeout.count()));
  if (ready < 0) {
    if (errno == EINTR) return std::nullopt;
    throw IoError(name_ + ": poll: " + std::strerror(errno));
  }
  if (ready == 0) return std::nullopt;
  sockaddr_in source{};
  socklen_t source_bytes = sizeof source;
  const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_TRUNC, reinterpret_cast<sockaddr*>(&source),
                               &source_bytes);
  if (n < 0) {
    if (errno == EAGAIN || errno == EINTR || errno == ECONNREFUSED) return std::nullopt;
    throw IoError(name_ + ": receive: " + std::strerror(errno));
  }
  if (from != nullptr) *from = {source.sin_addr.s_addr, ntohs(source.sin_port)};
  return std::min(static_cast<std::size_t>(n), buffer.size());
}

bool UdpSocket::send_to(const Endpoint& to, std::span<const std::byte> datagram) {
  const sockaddr_in addr = ipv4_address(to);
  const ssize_t n = ::sendto(fd_, datagram.data(), datagram.size(), 0, reinterpret_cast<const sockaddr*>(&addr),
                             sizeof addr);
  if (n >= 0) return true;
  // Nobody listening on loopback (ECONNREFUSED from an earlier datagram), or no buffer space:
  // the datagram is lost, as on any link.
  if (errno == ENOBUFS || errno == EAGAIN || errno == ECONNREFUSED || errno == EINTR) return false;
  throw IoError(name_ + ": send to " + to.text() + ": " + std::strerror(errno));
}

std::uint16_t UdpSocket::local_port() const {
  sockaddr_in addr{};
  socklen_t len = sizeof addr;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  return ntohs(addr.sin_port);
}

std::size_t UdpSocket::receive_buffer_bytes() const {
  int bytes = 0;
  socklen_t len = sizeof bytes;
  ::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, &len);
  return static_cast<std::size_t>(bytes);
}

}  // namespace terrascope
