// Device names and roles of the daemon's wire interface (server/README.md, "Device names"),
// shared by the Service's files.
#pragma once

#include <string>

namespace brainshift::server {

// Input roles: preop uploads, reconstructed US volumes, tracked 2D frames (issue 16).
inline constexpr const char* kMri = "MRI";
inline constexpr const char* kLabels = "LABELS";
inline constexpr const char* kMra = "MRA";
inline constexpr const char* kBrainMesh = "BRAIN_MESH";
inline constexpr const char* kTumorMesh = "TUMOR_MESH";
inline constexpr const char* kMraVessels = "MRA_VESSELS";
inline constexpr const char* kDoppler = "US_DOPPLER";
inline constexpr const char* kBmode = "US_BMODE";
inline constexpr const char* kDopplerFrame = "US_DOPPLER_FRAME";
inline constexpr const char* kBmodeFrame = "US_BMODE_FRAME";
// The TRANSFORM that maps the tracker's Reference frame to patient RAS (PLUS's name), and
// the role a third-party name for it takes with SetDeviceRole.
inline constexpr const char* kReferenceToRas = "ReferenceToRas";
inline constexpr const char* kReferenceToRasRole = "REFERENCE_TO_RAS";

// Answers and results.
inline constexpr const char* kJobDevice = "JOB";
inline constexpr const char* kDaemonDevice = "BRAINSHIFT";
inline constexpr const char* kDisplacement = "DISPLACEMENT";
inline constexpr const char* kWarpedMri = "WARPED_MRI";
inline constexpr const char* kSurface = "SURFACE";
inline constexpr const char* kVessels = "VESSELS";
inline constexpr const char* kTumor = "TUMOR";
inline constexpr const char* kProvenance = "PROVENANCE";
inline constexpr const char* kReconBmode = "RECON_BMODE";
inline constexpr const char* kReconDoppler = "RECON_DOPPLER";

inline bool is_preop_image(const std::string& r) { return r == kMri || r == kLabels || r == kMra; }
inline bool is_preop_mesh(const std::string& r) { return r == kBrainMesh || r == kTumorMesh || r == kMraVessels; }
inline bool is_us(const std::string& r) { return r == kDoppler || r == kBmode; }
inline bool is_us_frame(const std::string& r) { return r == kDopplerFrame || r == kBmodeFrame; }
// The messages of a registration's result set, DISPLACEMENT first and PROVENANCE last.
inline bool is_registration_result(const std::string& d) {
  return d == kDisplacement || d == kWarpedMri || d == kSurface || d == kVessels || d == kTumor || d == kProvenance;
}

}  // namespace brainshift::server
