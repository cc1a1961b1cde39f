// ProtocolError: the one exception type of protocol/.
//
// Thrown for any bad network or file input (malformed header, CRC mismatch, body larger than
// the configured limit, a field out of range) and for any value a caller asks us to encode
// that the wire cannot carry (a 21-byte device name, a 70000-voxel axis). The message always
// names the offending value. Callers that face the network catch ProtocolError, answer with a
// STATUS or drop the connection, and keep running: network input never aborts the daemon.
// Any other exception escaping protocol/ is a bug (the fuzzer treats it as a crash).
#pragma once

#include <stdexcept>
#include <string>

namespace brainshift::protocol {

class ProtocolError : public std::runtime_error {
 public:
  explicit ProtocolError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace brainshift::protocol
