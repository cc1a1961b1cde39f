// The recent poses of one tracked device and its pose at any time between them (issue 16):
// how a 2D frame gets its ProbeToReference when the pose streams as TRANSFORMs of its own,
// matched by time stamp (PLUS's tracker and video buffers do the same).
//
// The pose at time t between two recorded poses (t0, T0) and (t1, T1), t0 <= t <= t1:
// translation linear in t, rotation by spherical linear interpolation of the two
// rotations' unit quaternions (the shorter arc), at s = (t - t0) / (t1 - t0). A time
// outside the recorded span, or farther than max_gap_s from the recorded pose on either
// side, has no pose: the tracker lost the device then, and the frame is skipped as an
// invalid pose rather than posed by a guess. Times in seconds on one clock (the frames'
// time stamps plus the tracker-to-video offset, server/README.md); matrices 4x4 row-major,
// rigid, translations in mm.
#pragma once

#include "reconstruction/tracked_frame.h"

#include <cstddef>
#include <deque>
#include <optional>

namespace brainshift {

class PoseHistory {
 public:
  // Times this close to a recorded pose's are its time: the time stamps of two messages
  // that meant one instant differ by their fixed-point rounding (2^-32 s) and the sum of
  // an offset in double precision.
  static constexpr double kSameTimeS = 1e-6;

  // Keeps at most `capacity` poses (>= 2), the oldest dropped first.
  explicit PoseHistory(std::size_t capacity);

  // Records the pose at t_s. A pose stamped before the last one is out of time order and
  // is not recorded (returns false); one at the same time replaces it.
  bool add(double t_s, const Matrix4Rows& pose);

  // The interpolated pose at t_s, or nothing (see the header comment).
  std::optional<Matrix4Rows> at(double t_s, double max_gap_s) const;

  std::size_t size() const { return poses_.size(); }

 private:
  struct Stamped {
    double t_s;
    Matrix4Rows pose;
  };
  std::size_t capacity_;
  std::deque<Stamped> poses_;
};

}  // namespace brainshift
