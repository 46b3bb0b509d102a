#pragma once
// An Endpoint as an IPv4 socket address (names resolved with getaddrinfo); for the sockets'
// implementations only.

#include <netinet/in.h>

#include "core/link/udp_socket.hpp"

namespace terrascope {

// Throws IoError when the host is neither an IPv4 address nor a name that resolves to one.
sockaddr_in ipv4_address(const Endpoint& endpoint);

}  // namespace terrascope
