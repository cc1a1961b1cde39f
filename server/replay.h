// Replay of a session recording against a daemon: the driver of `brainshift replay`.
//
// The driver reads a recording (protocol/recording_reader.h), sends its received-direction
// messages in order, exactly as recorded (bytes and time stamps unchanged), and after each
// one sends a GET_STATUS named SYNC_<n> and reads until its STATUS comes back: since the
// daemon answers one session in order, every job the message started has been announced
// (STATUS "JOB" Queued) by then. It then waits until each announced job has reached its
// terminal STATUS, gives the job and the result messages that preceded it to the
// ResultWriter, and goes on. `real_speed` also keeps the recorded gaps between messages
// (time spent waiting for jobs counts towards a gap); otherwise it sends as fast as the
// jobs allow. `overrides` ("section.key=value") are sent as one SetParameters command
// after every SelectCase of the recording (server/README.md, "Replay"). Recorded GET_STATUS
// queries named SYNC_<n> (a replay's own, when a replayed session was recorded) are skipped.
//
// The transport is the only difference between replaying against a daemon (TCP) and
// `--offline` (local_transport.h: the same Service in-process, no sockets).
#pragma once

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "protocol/frame.h"
#include "protocol/frame_reader.h"
#include "protocol/tcp_socket.h"
#include "server/result_writer.h"

namespace brainshift::server {

class ReplayTransport {
 public:
  virtual ~ReplayTransport() = default;
  // Sends one complete message (header + body as on the wire).
  virtual void send(std::span<const std::byte> message) = 0;
  // The next message from the daemon, or nullopt if none came within `timeout`.
  // Throws protocol::ProtocolError if the daemon closed the connection.
  virtual std::optional<protocol::Frame> receive(std::chrono::milliseconds timeout) = 0;
};

class TcpReplayTransport : public ReplayTransport {
 public:
  TcpReplayTransport(const std::string& host, std::uint16_t port, std::chrono::milliseconds connect_timeout);
  void send(std::span<const std::byte> message) override;
  std::optional<protocol::Frame> receive(std::chrono::milliseconds timeout) override;

 private:
  protocol::TcpStream stream_;
  protocol::FrameReader reader_;
};

struct ReplayOptions {
  bool real_speed = false;
  std::vector<std::string> overrides;                 // "section.key=value"
  std::chrono::milliseconds job_timeout{600000};      // longest wait for one job, ms
  std::chrono::milliseconds reply_timeout{30000};     // longest wait for a SYNC reply, ms
};

struct ReplaySummary {
  std::size_t messages_sent = 0;       // from the recording
  std::size_t messages_received = 0;   // everything the daemon sent back
  std::vector<ReplayJob> jobs;         // without their result frames (given to the writer)
  std::vector<std::string> problems;   // FAIL replies and error STATUS, one line each
  std::optional<std::string> torn_tail;  // the recording's torn last record, if any
  double wall_s = 0;
};

// Throws std::runtime_error if the recording cannot be read, the daemon goes away, or a job
// or reply does not come within its timeout.
ReplaySummary replay_recording(const std::filesystem::path& recording, ReplayTransport& transport,
                               ResultWriter& writer, const ReplayOptions& options);

// "HOST:PORT" (IPv4 or localhost). Throws std::invalid_argument naming the text.
std::pair<std::string, std::uint16_t> parse_host_port(const std::string& text);

}  // namespace brainshift::server
