#include "core/link/tcp_socket.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/base/error.hpp"
#include "core/link/socket_address.hpp"

namespace terrascope {
namespace {

std::string system_error(const std::string& what) { return what + ": " + std::strerror(errno); }

// Waits for `events` on fd; false on timeout.
bool wait_for(int fd, short events, std::chrono::milliseconds timeout, const std::string& name) {
  pollfd p{fd, events, 0};
  for (;;) {
    const int ready = ::poll(&p, 1, static_cast<int>(timeout.count()));
    if (ready > 0) return true;
    if (ready == 0) return false;
    if (errno != EINTR) throw IoError(system_error(name + ": poll"));
  }
}

}  // namespace

std::unique_ptr<TcpConnection> TcpConnection::connect(const Endpoint& to, std::chrono::milliseconds timeout) {
  const sockaddr_in addr = ipv4_address(to);
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) throw IoError(system_error("tcp socket"));
  auto fail = [&](const std::string& why) {
    ::close(fd);
    throw IoError("connect to " + to.text() + ": " + why);
  };
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 && errno != EINPROGRESS) {
    fail(std::strerror(errno));
  }
  if (!wait_for(fd, POLLOUT, timeout, "connect to " + to.text())) fail("timed out");
  int error = 0;
  socklen_t len = sizeof error;
  ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &len);
  if (error != 0) fail(std::strerror(error));
  return std::make_unique<TcpConnection>(fd, to.text());
}

TcpConnection::TcpConnection(int fd, std::string peer) : fd_(fd), peer_(std::move(peer)) {
  const int flags = ::fcntl(fd_, F_GETFL);
  ::fcntl(fd_, F_SETFL, flags | O_NONBLOCK);
  const int one = 1;
  ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
}

TcpConnection::~TcpConnection() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<std::size_t> TcpConnection::read(std::span<std::byte> buffer, std::chrono::milliseconds timeout) {
  if (!wait_for(fd_, POLLIN, timeout, peer_)) return std::size_t{0};
  const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), 0);
  if (n > 0) return static_cast<std::size_t>(n);
  if (n == 0) return std::nullopt;
  if (errno == EAGAIN || errno == EINTR) return std::size_t{0};
  throw IoError(system_error(peer_ + ": read"));
}

void TcpConnection::write_all(std::span<const std::byte> bytes, std::chrono::milliseconds timeout) {
  while (!bytes.empty()) {
    const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (n > 0) {
      bytes = bytes.subspan(static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) throw IoError(system_error(peer_ + ": write"));
    if (!wait_for(fd_, POLLOUT, timeout, peer_)) throw IoError(peer_ + ": write: no progress, the peer is not reading");
  }
}

TcpListener::TcpListener(const Endpoint& local) : name_("tcp " + local.text()) {
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw IoError(system_error(name_));
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  const sockaddr_in addr = ipv4_address(local);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd_, 4) != 0) {
    const std::string why = system_error(name_ + ": cannot listen");
    ::close(fd_);
    throw IoError(why);
  }
}

TcpListener::~TcpListener() {
  if (fd_ >= 0) ::close(fd_);
}

std::unique_ptr<TcpConnection> TcpListener::accept(std::chrono::milliseconds timeout) {
  if (!wait_for(fd_, POLLIN, timeout, name_)) return nullptr;
  sockaddr_in peer{};
  socklen_t len = sizeof peer;
  const int fd = ::accept4(fd_, reinterpret_cast<sockaddr*>(&peer), &len, SOCK_CLOEXEC);
  if (fd < 0) {
    if (errno == EAGAIN || errno == EINTR || errno == ECONNABORTED) return nullptr;
    throw IoError(system_error(name_ + ": accept"));
  }
  char host[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &peer.sin_addr, host, sizeof host);
  return std::make_unique<TcpConnection>(fd, std::string(host) + ":" + std::to_string(ntohs(peer.sin_port)));
}

std::uint16_t TcpListener::local_port() const {
  sockaddr_in addr{};
  socklen_t len = sizeof addr;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  return ntohs(addr.sin_port);
}

}  // namespace terrascope
