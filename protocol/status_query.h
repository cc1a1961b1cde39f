// Asking a daemon where it stands: one GET_STATUS on a fresh connection, and its STATUS
// answer (the client side of `brainshift status` and of the daemon benchmark).
//
// The answer is the STATUS on the query's own device name; a daemon-level fault (too many
// connections, a malformed message) comes on "BRAINSHIFT" and is returned too. Other
// messages (job STATUS, results broadcast to a session that selected no case) are skipped.
// Everything, connect included, within `timeout` of the call; throws ProtocolError
// (TimeoutError on a timeout) naming what failed.
#pragma once

#include <cstdint>
#include <string>

#include "protocol/status_codec.h"
#include "protocol/tcp_socket.h"

namespace brainshift::protocol {

Status query_status(const std::string& ipv4, std::uint16_t port, Milliseconds timeout,
                    const std::string& device = "CLI_STATUS");

}  // namespace brainshift::protocol
