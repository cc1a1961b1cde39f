// ITK translation unit: includes no core/ header that pulls in Eigen (DESIGN.md section 3).
#include "imaging/distance_map.h"

#include "imaging/image_grid.h"

#include <itkImage.h>
#include <itkSignedMaurerDistanceMapImageFilter.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace brainshift {

ScalarVolume distance_from_boundary_mm(const Volume<std::uint8_t>& mask) {
  const ImageGrid grid(mask, "vessel mask");
  using MaskImage = itk::Image<std::uint8_t, 3>;
  using DistanceImage = itk::Image<float, 3>;
  // The transform runs on the background: for a voxel outside ITK's object, Maurer's signed
  // distance (outside positive) is the distance to the nearest object voxel centre, which
  // is what the DBF of a mask voxel is.
  auto background = MaskImage::New();
  MaskImage::SizeType size;
  MaskImage::SpacingType spacing;
  for (int d = 0; d < 3; ++d) {
    size[d] = static_cast<itk::SizeValueType>(mask.size[d]);
    spacing[d] = grid.spacing_mm()[d];
  }
  background->SetRegions(MaskImage::RegionType(size));
  background->SetSpacing(spacing);
  background->Allocate();
  std::uint8_t* out = background->GetBufferPointer();
  bool any_background = false;
  for (std::size_t n = 0; n < mask.voxels.size(); ++n) {
    out[n] = mask.voxels[n] == 0 ? 1 : 0;
    any_background = any_background || out[n] != 0;
  }
  if (!any_background) throw std::invalid_argument("vessel mask: every voxel is inside, no boundary to measure from");

  auto filter = itk::SignedMaurerDistanceMapImageFilter<MaskImage, DistanceImage>::New();
  filter->SetInput(background);
  filter->SetBackgroundValue(0);
  filter->SetInsideIsPositive(false);
  filter->SetSquaredDistance(false);
  filter->SetUseImageSpacing(true);
  filter->Update();

  ScalarVolume dbf = make_volume<float>(mask.size, mask.X_ras_ijk);
  const float* distance = filter->GetOutput()->GetBufferPointer();
  for (std::size_t n = 0; n < dbf.voxels.size(); ++n)
    dbf.voxels[n] = mask.voxels[n] != 0 ? std::round(std::max(distance[n], 0.f) * 1e4f) * 1e-4f : 0.f;
  return dbf;
}

}  // namespace brainshift
