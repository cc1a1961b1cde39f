// The ellipsoid anatomy shared by the phantom tests, built once per test binary.
#pragma once

#include "preop/phantom/ellipsoid_anatomy.h"

namespace brainshift::test {

inline const Anatomy& ellipsoid_anatomy() {
  static const Anatomy anatomy = make_ellipsoid_anatomy({}, 1);
  return anatomy;
}

}  // namespace brainshift::test
