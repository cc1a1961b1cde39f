// SendGate: one bulk message at a time on the wire, across all the connections of a daemon.
//
// Why (issue 15): a reply (the STATUS of a GET_STATUS) goes ahead of queued results only at
// message boundaries (connection.h), so it waits for the bulk message in flight to its peer.
// When 8 viewers are sent their 28 MB WARPED_MRI at once, every message shares the 2 cores
// with the 7 others and ends only near the end of the whole result set: 0.2 s. One at a
// time, each takes the machine for about 25 ms, and a writer that waits for its turn has not
// begun its bulk message, so a reply posted meanwhile goes out at once.
// Rules:
//   - a writer joins the line before it begins a message of at least kGatedMessageBytes,
//     waits for its turn, and gives the gate back when the message is sent;
//   - turns go in the order the places were taken, to the first writer that is waiting;
//   - a wait ends early when the waiter's `give_up` says so (its peer has a reply to send,
//     or it stops); the writer keeps its place, and the turn passes over it while it is
//     away, so neither a reply nor a peer that takes no bytes holds up the others;
//   - `poke` makes every waiter ask its `give_up` again, and so does each kRecheck;
//   - a holder whose peer takes no bytes for kHoldWhileStalled gives the gate back until the
//     peer reads again (Connection::write_loop), and then takes the first place: its message
//     is in flight, and its peer's replies wait for the end of it.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>

namespace brainshift::server {

// Messages this large take turns (the result set's DISPLACEMENT and WARPED_MRI); replies,
// STATUS and the small result messages never wait for the gate.
inline constexpr std::uint64_t kGatedMessageBytes = std::uint64_t{1} << 20;  // bytes

class SendGate {
 public:
  using Place = std::uint64_t;

  // A place at the end of the line (or at its head, for a message already in flight), kept
  // until its turn is taken or it is left.
  Place join_line();
  Place join_line_first();
  // Waits for the turn of `place`. True: the caller holds the gate and the place is used
  // up. False, as soon as `give_up()` returns true (asked under the gate's lock: keep it
  // short): the place is kept for a later wait.
  bool wait_turn(Place place, const std::function<bool()>& give_up);
  void leave_line(Place place);
  void release();
  // Wakes the waiters to ask their `give_up` again.
  void poke();

  static constexpr std::chrono::milliseconds kRecheck{100};
  // A holder whose peer takes no byte for this long gives the gate back until it reads
  // again; a viewer that reads drains a loopback socket's buffer in a few ms.
  static constexpr std::chrono::milliseconds kHoldWhileStalled{20};

 private:
  struct InLine {
    Place place = 0;
    bool waiting = false;  // in wait_turn now; the turn passes over places that are not
  };

  std::mutex mutex_;
  std::condition_variable changed_;
  bool held_ = false;
  Place next_place_ = 0;
  std::deque<InLine> line_;  // in the order the places were taken
};

}  // namespace brainshift::server
