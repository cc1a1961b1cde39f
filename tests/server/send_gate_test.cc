// The daemon's SendGate (server/send_gate.h): one holder at a time, turns in the order the
// places were taken, and a waiter that gives up keeps its place while the turn passes over it.
#include <catch2/catch.hpp>

#include <array>
#include <atomic>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "server/send_gate.h"

using namespace brainshift::server;

namespace {

// Spins until `flag` is set (a waiter's give_up sets it: the waiter is then in wait_turn).
void wait_until(const std::atomic<bool>& flag) {
  while (!flag.load()) std::this_thread::yield();
}

// Who held the gate, in order; each holder gives it back at once.
struct Holders {
  std::mutex mutex;
  std::vector<char> order;
  void hold_and_release(SendGate& gate, char who) {
    {
      std::lock_guard lock(mutex);
      order.push_back(who);
    }
    gate.release();
  }
};

// Starts a waiter for `place` that never gives up and, with the turn, notes `who` in
// `holders` and gives the gate back; returns once the waiter is in wait_turn.
std::thread start_waiter(SendGate& gate, SendGate::Place place, Holders& holders, char who) {
  auto waiting = std::make_shared<std::atomic<bool>>(false);  // asked again at each recheck
  std::thread t([&gate, &holders, place, who, waiting] {
    if (gate.wait_turn(place, [waiting] {
          waiting->store(true);
          return false;
        })) {
      holders.hold_and_release(gate, who);
    }
  });
  wait_until(*waiting);
  return t;
}

}  // namespace

TEST_CASE("the send gate gives its turns in the order the places were taken", "[send_gate]") {
  SendGate gate;
  REQUIRE(gate.wait_turn(gate.join_line(), [] { return false; }));  // the main thread holds it

  const std::array<SendGate::Place, 3> places{gate.join_line(), gate.join_line(), gate.join_line()};
  const std::array<char, 3> names{'a', 'b', 'c'};
  Holders holders;
  std::vector<std::thread> waiters;
  for (int w = 2; w >= 0; --w) waiters.push_back(start_waiter(gate, places[w], holders, names[w]));  // reverse order
  gate.release();
  for (auto& t : waiters) t.join();
  CHECK(holders.order == std::vector<char>{'a', 'b', 'c'});
}

TEST_CASE("a waiter that gives up keeps its place: the turn passes over it while it is away", "[send_gate]") {
  SendGate gate;
  REQUIRE(gate.wait_turn(gate.join_line(), [] { return false; }));
  const SendGate::Place a = gate.join_line();
  const SendGate::Place b = gate.join_line();
  const SendGate::Place c = gate.join_line();

  // a asks and gives up (its peer has a reply to send): not holding, still in line.
  CHECK_FALSE(gate.wait_turn(a, [] { return true; }));

  Holders holders;
  std::atomic<bool> b_waiting{false}, b_holds{false};
  std::atomic<bool> b_may_release{false};
  std::thread tb([&] {
    // b never gives up, so wait_turn returns only with the turn.
    b_holds.store(gate.wait_turn(b, [&] {
      b_waiting.store(true);
      return false;
    }));
    wait_until(b_may_release);
    holders.hold_and_release(gate, 'b');
  });
  wait_until(b_waiting);
  std::thread tc = start_waiter(gate, c, holders, 'c');
  gate.release();  // a is away: b gets the turn
  wait_until(b_holds);

  // a comes back while b holds: its place is before c's.
  std::thread ta = start_waiter(gate, a, holders, 'a');
  b_may_release.store(true);
  for (std::thread* t : {&ta, &tb, &tc}) t->join();
  CHECK(holders.order == std::vector<char>{'b', 'a', 'c'});
}

TEST_CASE("a place taken first goes ahead of the line", "[send_gate]") {
  SendGate gate;
  REQUIRE(gate.wait_turn(gate.join_line(), [] { return false; }));
  const SendGate::Place later = gate.join_line();
  const SendGate::Place in_flight = gate.join_line_first();
  Holders holders;
  std::thread t_later = start_waiter(gate, later, holders, 'l');
  std::thread t_first = start_waiter(gate, in_flight, holders, 'f');
  gate.release();
  t_later.join();
  t_first.join();
  CHECK(holders.order == std::vector<char>{'f', 'l'});
}

TEST_CASE("a place that left the line is never served", "[send_gate]") {
  SendGate gate;
  REQUIRE(gate.wait_turn(gate.join_line(), [] { return false; }));
  const SendGate::Place gone = gate.join_line();
  const SendGate::Place next = gate.join_line();
  gate.leave_line(gone);
  std::atomic<bool> next_waiting{false};
  std::atomic<bool> next_held{false};
  std::thread t([&] {
    next_held = gate.wait_turn(next, [&] {
      next_waiting.store(true);
      return false;
    });
  });
  wait_until(next_waiting);
  gate.release();
  t.join();
  CHECK(next_held.load());
  CHECK_THROWS_WITH(gate.wait_turn(gone, [] { return false; }), Catch::Contains("not in line"));
  gate.release();
}
