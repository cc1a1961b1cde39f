// ITK translation unit: includes no core/ header that pulls in Eigen (DESIGN.md section 3).
#include "imaging/mask_components.h"

#include "imaging/image_grid.h"

#include <itkConnectedComponentImageFilter.h>
#include <itkImage.h>
#include <itkRelabelComponentImageFilter.h>

#include <stdexcept>

namespace brainshift {

LargestComponent largest_connected_component(const Volume<std::uint8_t>& mask) {
  const ImageGrid grid(mask, "mask");
  using MaskImage = itk::Image<std::uint8_t, 3>;
  using ComponentImage = itk::Image<std::uint32_t, 3>;
  auto input = MaskImage::New();
  MaskImage::SizeType size;
  for (int d = 0; d < 3; ++d) size[d] = static_cast<itk::SizeValueType>(mask.size[d]);
  input->SetRegions(MaskImage::RegionType(size));
  input->Allocate();
  std::uint8_t* in = input->GetBufferPointer();
  bool any = false;
  for (std::size_t n = 0; n < mask.voxels.size(); ++n) {
    in[n] = mask.voxels[n] != 0;
    any = any || in[n];
  }
  if (!any) throw std::invalid_argument("mask: no voxel is set, no component to keep");

  auto label = itk::ConnectedComponentImageFilter<MaskImage, ComponentImage>::New();
  label->SetInput(input);
  label->SetFullyConnected(false);  // faces only: a mesh's tets connect through faces
  auto relabel = itk::RelabelComponentImageFilter<ComponentImage, ComponentImage>::New();
  relabel->SetInput(label->GetOutput());
  relabel->Update();

  LargestComponent out;
  out.components = static_cast<std::int64_t>(relabel->GetNumberOfObjects());
  out.mask = make_volume<std::uint8_t>(mask.size, mask.X_ras_ijk, 0);
  const std::uint32_t* component = relabel->GetOutput()->GetBufferPointer();
  for (std::size_t n = 0; n < mask.voxels.size(); ++n) {
    out.mask.voxels[n] = component[n] == 1;  // 1: the largest after relabelling
    out.removed_voxels += in[n] && component[n] != 1;
  }
  return out;
}

}  // namespace brainshift
