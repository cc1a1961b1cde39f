// The case folder manifest `case.json` (written by `brainshift phantom`, or by a user for
// their own data): every file of the case with its role, frame and units, e.g.
//   {"case_id": "colin27-s1",
//    "files": [{"role": "mri", "path": "mri_t1.nii.gz", "frame": "RAS", "units": "mm"}, ...],
//    "initial_vessel_mm": 5.1, ...}
// Paths are relative to the folder (absolute paths are allowed). Roles used by model
// building: "mri", "labels", "mra"; by registration: "doppler", "bmode".
// "frame" is the frame of positions (a volume's grid, a point list). A vector file (role
// "true_displacement", the phantom's forward field) also states the frame of its vector
// components, "component_frame": "LPS" or "RAS" (imaging/image_io.h); its readers
// (`evaluate`) honour it and refuse a vector file that does not state it.
// A freehand 2D sweep (issue 16; `phantom --sweep 2d`) is two PLUS sequence files, roles
// "sweep_bmode" and "sweep_doppler", and a top-level "sweep" object: "transform" (the
// per-frame pose's name, e.g. "ProbeToReference"), "image_to_probe" and "reference_to_ras"
// (16 numbers each, 4x4 row-major, mm).
#pragma once

#include <array>
#include <map>
#include <string>

namespace brainshift {

struct CaseManifest {
  std::string folder;
  std::string folder_name;                  // the folder's last path component ("b" for "a/b/")
  std::string case_id;                      // "case_id" key, else folder_name
  std::map<std::string, std::string> files;  // role -> absolute path
  std::map<std::string, std::string> component_frames;  // role -> "component_frame" where given
  std::string text;                         // the manifest's JSON text

  // Path of a role; throws std::invalid_argument naming the role and the manifest.
  std::string path(const std::string& role) const;
  // The component frame of a vector file's role ("LPS" or "RAS"); throws
  // std::invalid_argument naming the role and the manifest when it is not stated.
  std::string component_frame(const std::string& role) const;
};

// Throws std::runtime_error naming the folder/file when the manifest is missing or
// malformed, or lists a file that does not exist.
CaseManifest read_case_manifest(const std::string& folder);

// The case's freehand sweep (see above). Throws std::invalid_argument naming the manifest
// and what is missing (no "sweep", a role, a matrix of other than 16 numbers).
struct CaseSweep {
  std::string bmode_path, doppler_path;  // PLUS sequence files
  std::string transform;                 // per-frame transform name, without "Transform"
  std::array<double, 16> image_to_probe{};
  std::array<double, 16> reference_to_ras{};
};
CaseSweep read_case_sweep(const CaseManifest& manifest);

}  // namespace brainshift
