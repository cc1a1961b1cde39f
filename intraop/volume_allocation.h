// Allocation of the large output volumes of the image update (a 181 x 217 x 181 vector
// field is 85 MB) with transparent huge pages advised (Linux madvise(MADV_HUGEPAGE)).
// First touching 4 KiB pages costs about 8 ms per MB on the project's 2-core machine, 0.2-0.3
// ms per MB with 2 MiB pages: for the image update the page faults, not the arithmetic,
// were the cost. The advice is a hint; where it is refused the volume is the same.
#pragma once

#include "core/volume.h"

#include <array>
#include <cstddef>
#include <cstdint>

namespace brainshift {

// Advises huge pages for the whole 2 MiB pages inside [data, data + bytes); no-op when
// the region holds none or the system refuses.
void advise_huge_pages(void* data, std::size_t bytes);

// make_volume (core/volume.h) with the buffer advised before it is first written.
template <typename T>
Volume<T> make_volume_huge_pages(const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X_ras_ijk,
                                 T fill = T{}) {
  Volume<T> v;
  v.size = size;
  v.X_ras_ijk = X_ras_ijk;
  const auto count = static_cast<std::size_t>(size[0] * size[1] * size[2]);
  v.voxels.reserve(count);
  advise_huge_pages(v.voxels.data(), count * sizeof(T));
  v.voxels.assign(count, fill);
  return v;
}

}  // namespace brainshift
