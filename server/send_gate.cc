#include "server/send_gate.h"

#include <algorithm>
#include <stdexcept>

namespace brainshift::server {

SendGate::Place SendGate::join_line() {
  std::lock_guard lock(mutex_);
  line_.push_back({next_place_, false});
  return next_place_++;
}

SendGate::Place SendGate::join_line_first() {
  std::lock_guard lock(mutex_);
  line_.push_front({next_place_, false});
  return next_place_++;
}

bool SendGate::wait_turn(Place place, const std::function<bool()>& give_up) {
  std::unique_lock lock(mutex_);
  const auto mine = [&] {
    const auto it = std::find_if(line_.begin(), line_.end(), [&](const InLine& e) { return e.place == place; });
    if (it == line_.end()) throw std::logic_error("SendGate: a wait for a place not in line");
    return it;
  };
  mine()->waiting = true;
  for (;;) {
    const auto first_waiting = std::find_if(line_.begin(), line_.end(), [](const InLine& e) { return e.waiting; });
    if (!held_ && first_waiting->place == place) {
      line_.erase(first_waiting);
      held_ = true;
      return true;
    }
    if (give_up()) {
      mine()->waiting = false;
      changed_.notify_all();  // the turn may now pass to a writer behind this one
      return false;
    }
    changed_.wait_for(lock, kRecheck);
  }
}

void SendGate::leave_line(Place place) {
  {
    std::lock_guard lock(mutex_);
    std::erase_if(line_, [&](const InLine& e) { return e.place == place; });
  }
  changed_.notify_all();
}

void SendGate::release() {
  {
    std::lock_guard lock(mutex_);
    held_ = false;
  }
  changed_.notify_all();
}

void SendGate::poke() { changed_.notify_all(); }

}  // namespace brainshift::server
