// Reading and writing volumes (MRI, MRA, labels, Doppler/B-mode US, displacement fields)
// in NIfTI (.nii, .nii.gz), NRRD (.nrrd, .nhdr) and MetaImage (.mha, .mhd) through ITK.
//
// Frames: in memory every volume is patient RAS (Volume::X_ras_ijk, mm); on disk ITK's LPS
// convention holds (origin and direction in LPS). This file is the only place converting:
//   p_ras = F p_lps, F = diag(-1, -1, 1), so X_ras_ijk = F [D diag(spacing) | origin].
// Displacement vectors are RAS mm in memory; their components are written in LPS (x and y
// negated), as ITK and 3D Slicer expect of a grid transform / displacement field, and are
// converted back on reading (an elastix/transformix deformationField reads correctly).
// Compression is on for .nii.gz, .nrrd and .mha (all pixel types), off for .nii, .nhdr
// (detached raw data) and .mhd.
//
// Errors: std::runtime_error naming the file and the problem (missing file, not an image,
// truncated/corrupt data, unsupported extension, wrong pixel type or number of components,
// an image that is not 3D). std::invalid_argument for a volume that cannot be written
// (voxel count not matching size, zero spacing, sheared X_ras_ijk).
#pragma once

#include "core/volume.h"

#include <string>

namespace brainshift {

// Any scalar pixel type, converted to float.
ScalarVolume read_scalar_volume(const std::string& path);

// A label map: every value must be an integer in [0, 65535] (integer pixel types, or
// float files holding only such integers); any other value is an error naming the voxel.
LabelVolume read_label_volume(const std::string& path);

// The frame of a displacement field's vector components on disk. LPS is what ITK, 3D
// Slicer, elastix and this program write, and what every reader here assumes unless told;
// RAS is what some tools store. A case manifest states it for each vector file
// ("component_frame", preop/case_manifest.h); it is unrelated to the geometry, whose frame
// the file format fixes (NIfTI: RAS sform, read through ITK's LPS).
enum class ComponentFrame { kLps, kRas };
std::string to_string(ComponentFrame frame);  // "LPS", "RAS"
// "LPS" or "RAS"; anything else throws std::invalid_argument naming `context` and the value.
ComponentFrame parse_component_frame(const std::string& text, const std::string& context);

// A 3-component displacement field (mm), its components converted from `components` to
// RAS (in memory every vector is RAS).
VectorVolume read_vector_volume(const std::string& path, ComponentFrame components = ComponentFrame::kLps);

// The format follows the extension (see above). Scalars are written as float, labels as
// uint16, vectors as 3 x float with LPS components.
void write_volume(const std::string& path, const ScalarVolume& volume);
void write_volume(const std::string& path, const LabelVolume& volume);
void write_volume(const std::string& path, const VectorVolume& volume);

}  // namespace brainshift
