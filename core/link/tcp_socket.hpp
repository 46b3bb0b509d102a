#pragma once
// TCP for the robot link's stream (POSIX): a listener on the robot side, a connection on both.
// Reads and writes take timeouts; errors are IoErrors naming the peer and the system's reason.

#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "core/link/udp_socket.hpp"

namespace terrascope {

class TcpConnection {
 public:
  // Throws IoError when nobody accepts within `timeout` (refused, unreachable, timed out).
  static std::unique_ptr<TcpConnection> connect(const Endpoint& to, std::chrono::milliseconds timeout);
  TcpConnection(int fd, std::string peer);
  ~TcpConnection();
  TcpConnection(const TcpConnection&) = delete;
  TcpConnection& operator=(const TcpConnection&) = delete;

  // Bytes read into `buffer`: 0 when none came within `timeout`; nothing when the peer closed
  // the connection. Throws IoError on a reset or other error.
  std::optional<std::size_t> read(std::span<std::byte> buffer, std::chrono::milliseconds timeout);
  // Writes all of it, or throws IoError (peer gone, or no progress within `timeout`).
  void write_all(std::span<const std::byte> bytes, std::chrono::milliseconds timeout);
  const std::string& peer() const { return peer_; }

 private:
  int fd_ = -1;
  std::string peer_;
};

class TcpListener {
 public:
  explicit TcpListener(const Endpoint& local);  // throws IoError when the port is taken
  ~TcpListener();
  TcpListener(const TcpListener&) = delete;
  TcpListener& operator=(const TcpListener&) = delete;

  // A connection, or nothing when none came within `timeout`.
  std::unique_ptr<TcpConnection> accept(std::chrono::milliseconds timeout);
  std::uint16_t local_port() const;

 private:
  int fd_ = -1;
  std::string name_;
};

}  // namespace terrascope
