// The model bundle: everything intraop registration needs about one patient, built once
// before surgery and loaded later (by `register`, by the daemon after a restart) without
// recomputing the compliance.
//
// File layout (little-endian), version kFormatVersion:
//   16 bytes  magic "BRAINSHIFTMODEL" + NUL
//   u32       format version
//   u32       0 (reserved)
//   u64       header size H
//   H bytes   header, JSON (UTF-8): format, versions, case id, parameters (YAML text),
//             MRI geometry, input checksums, mesh figures, and the section table
//             [{name, dtype (f64|f32|i32|u8), rows, cols, offset, bytes}] with offsets
//             from the start of the section area
//   sections  raw arrays, row-major, in table order
//   32 bytes  SHA-256 of every byte before it
// Saving writes a temporary file beside the target, fsyncs it and renames it over the
// target, so a half-written bundle never replaces a good one. Loading refuses a bad magic,
// another format version, a truncated file and a checksum mismatch, naming the problem.
// The bundle holds no timestamps or timings: the same inputs give the same bytes.
// Positions in patient RAS mm; compliance in mm/N.
#pragma once

#include "core/compliance.h"
#include "core/parameters.h"
#include "core/registration_engine.h"

#include <array>
#include <cstdint>
#include <map>
#include "core/volume.h"

#include <string>
#include <vector>

namespace brainshift {

struct ModelBundle {
  static constexpr std::uint32_t kFormatVersion = 1;

  std::string case_id;
  Parameters parameters;  // those the model was built with (materials are baked into C)
  BrainModel model;       // mesh with labels and materials, BCs, surface, MRA skeleton
  std::vector<double> vessel_radii_mm;  // #vessel points, or empty
  Compliance compliance;  // C = J K0^-1 J^T over surface vertices then vessel points
  ScalarVolume mri;     // the preop MRI: its grid carries the output field; warped intraop
  LabelVolume labels;   // the label map on the MRI grid (warped intraop with the MRI)
  std::map<std::string, std::string> input_sha256;  // role -> hex digest of the input file
  std::string software_version;                     // set by save_model_bundle
};

// Atomic write (temporary name, fsync, rename). Returns the bundle's SHA-256 (hex).
// Throws std::runtime_error naming the path on I/O failure.
std::string save_model_bundle(const std::string& path, const ModelBundle& bundle);

// Throws std::runtime_error naming the path and the problem (missing, not a bundle,
// format version, truncated, checksum mismatch, inconsistent sections).
ModelBundle load_model_bundle(const std::string& path, std::string* sha256_hex = nullptr);

// SHA-256 (hex) of a file's bytes, for input checksums in bundles and provenance.
std::string file_sha256(const std::string& path);

}  // namespace brainshift
