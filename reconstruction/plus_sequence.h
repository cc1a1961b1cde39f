// Reading PLUS toolkit sequence files: the freehand tracked-ultrasound recordings of PLUS,
// CustusX and 3D Slicer (.seq.mha, .igs.mha, .mha, .seq.nrrd, .igs.nrrd, .nrrd).
//
// A sequence is a stack of N 8-bit frames of W x H pixels with, for every frame, fields
// named Seq_Frame<number>_<field> (the number zero-padded, usually to 4 digits):
//   <Name>Transform        16 numbers, a 4x4 row-major matrix (translations in mm), e.g.
//                          ImageToReferenceTransform, ProbeToTrackerTransform
//   <Name>TransformStatus  OK or anything else (INVALID); a missing status means OK
//   Timestamp              tracker clock, s
//   ImageStatus            OK or INVALID (PLUS writes it as Status in NRRD files); the
//                          pixels of an invalid image are still in the file (blank)
// Other frame fields (FrameNumber, UnfilteredTimestamp, ...) are ignored.
//
// Two containers hold the same content; the container is told by the content, not the
// extension:
//  - MetaImage: ASCII lines "Key = Value" ending with "ElementDataFile = LOCAL", then the
//    pixels. NDims = 3 with DimSize = W H N (or NDims = 4, DimSize = W H 1 N),
//    ElementType = MET_UCHAR, ElementNumberOfChannels absent or 1, CompressedData = True
//    for a zlib stream of the whole pixel block (CompressedDataSize bytes if given).
//  - NRRD: "NRRD0001" to "NRRD0005", "field: value" and "key:=value" lines, a blank line,
//    then the pixels. type uint8 (uchar, unsigned char, uint8_t), dimension 3 with
//    sizes W H N (or 4 with W H 1 N), encoding raw or gzip (gz); frame fields are key:=value.
// In both, the optional kinds (MetaImage Kinds) must be domain ... domain list (or time),
// and the pixels are frame after frame, row after row (pixel (c, r) of frame f at
// (f * H + r) * W + c). UltrasoundImageOrientation (NRRD: "ultrasound image orientation")
// and UltrasoundImageType ("ultrasound image type") are kept as strings: the pixels are
// returned as stored, not flipped to any orientation.
//
// Errors: std::runtime_error naming the file and the problem (unreadable file, unknown
// container, bad or missing DimSize/sizes, unsupported type, channels, encoding or
// detached data file, more frames or bytes than PlusSequenceOptions allows (checked before
// allocating anything), a transform with other than 16 numbers, a frame field for a frame
// number >= N, truncated or corrupt pixel data, a missing requested transform).
#pragma once

#include "reconstruction/tracked_frame.h"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace brainshift {

// One frame's value of a named transform.
struct PlusPose {
  Matrix4Rows matrix = kIdentity4;  // row-major 4x4, translations in mm; identity if the frame has none
  bool valid = false;               // the frame has the matrix and its status is OK (or absent)
};

struct PlusSequence {
  int columns = 0;                   // W, pixels
  int rows = 0;                      // H, pixels
  std::vector<TrackedFrame> frames;  // N frames, pixels copied; see PlusSequenceOptions::transform
  // Every transform found, by name without the "Transform" suffix ("ImageToReference",
  // "ProbeToTracker"; std::map keeps them sorted), one PlusPose per frame. For composing,
  // e.g. ProbeToReference * ImageToProbe when the file has no ImageToReference.
  std::map<std::string, std::vector<PlusPose>> transforms;
  std::string image_orientation;               // UltrasoundImageOrientation (MF, MN, UF, UN, ...), "" if absent
  std::string image_type;                      // UltrasoundImageType (BRIGHTNESS, ...), "" if absent
  std::map<std::string, std::string> header;   // every other non-frame field, verbatim (DimSize, ElementSpacing, space origin, ...)
};

struct PlusSequenceOptions {
  // The transform giving each frame's image_to_reference_mm and, with the ImageStatus,
  // its pose_valid. "" means "ImageToReference"; a name the file lacks is an error listing
  // the names found.
  std::string transform = "";
  std::int64_t max_frames = 20000;         // more frames claimed (DimSize/sizes) is an error
  std::int64_t max_bytes = 2'000'000'000;  // more pixel bytes (W * H * N) is an error
};

PlusSequence read_plus_sequence(const std::string& path, const PlusSequenceOptions& options = {});

// The transform names (as in PlusSequence::transforms, sorted) from the header alone,
// without reading the pixels; throws on an unreadable file or a malformed header.
std::vector<std::string> plus_transform_names(const std::string& path);

}  // namespace brainshift
