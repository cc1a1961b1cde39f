// Reading and writing PLUS toolkit sequence files: the freehand tracked-ultrasound
// recordings of PLUS, CustusX and 3D Slicer (.seq.mha, .igs.mha, .mha, .seq.nrrd, .igs.nrrd,
// .nrrd; written as MetaImage, .igs.mha or .seq.mha).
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
//    ElementType = MET_UCHAR, ElementNumberOfChannels absent or 1 (or 3: RGB frames; in
//    both containers RGB is mapped to one intensity a pixel as
//    PlusSequenceOptions::channel says, frame_intensity.h), CompressedData = True
//    for a zlib stream of the whole pixel block (CompressedDataSize bytes if given).
//  - NRRD: "NRRD0001" to "NRRD0005", "field: value" and "key:=value" lines, a blank line,
//    then the pixels. type uint8 (uchar, unsigned char, uint8_t), dimension 3 with
//    sizes W H N (or 4 with W H 1 N; RGB frames have a first axis of 3, kind RGB-color,
//    3-color or vector), encoding raw or gzip (gz); frame fields are key:=value.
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

#include "reconstruction/frame_intensity.h"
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

// Per transform name (without the "Transform" suffix), one pose per frame.
using PlusTransforms = std::map<std::string, std::vector<PlusPose>>;

struct PlusSequence {
  int columns = 0;                   // W, pixels
  int rows = 0;                      // H, pixels
  std::vector<TrackedFrame> frames;  // N frames, pixels copied; see PlusSequenceOptions::transform
  // Every transform found, by name without the "Transform" suffix ("ImageToReference",
  // "ProbeToTracker"; std::map keeps them sorted), one PlusPose per frame. For composing,
  // e.g. ProbeToReference * ImageToProbe when the file has no ImageToReference.
  PlusTransforms transforms;
  std::string image_orientation;               // UltrasoundImageOrientation (MF, MN, UF, UN, ...), "" if absent
  std::string image_type;                      // UltrasoundImageType (BRIGHTNESS, ...), "" if absent
  std::map<std::string, std::string> header;   // every other non-frame field, verbatim (DimSize, ElementSpacing, space origin, ...)
};

struct PlusSequenceOptions {
  // The transform giving each frame's image_to_reference_mm and, with the ImageStatus,
  // its pose_valid. "" means "ImageToReference"; a name the file lacks is an error listing
  // the names found.
  std::string transform = "";
  FrameChannel channel = FrameChannel::kBmode;  // how RGB frames become one intensity (frame_intensity.h)
  std::int64_t max_frames = 20000;         // more frames claimed (DimSize/sizes) is an error
  std::int64_t max_bytes = 2'000'000'000;  // more pixel bytes (W * H * N) is an error
};

PlusSequence read_plus_sequence(const std::string& path, const PlusSequenceOptions& options = {});

// The transform names (as in PlusSequence::transforms, sorted) from the header alone,
// without reading the pixels; throws on an unreadable file or a malformed header.
std::vector<std::string> plus_transform_names(const std::string& path);

// Writing, the reader's inverse (MetaImage, the container PLUS writes): the N frames'
// pixels (all of one size W x H) as NDims = 3, DimSize = W H N, MET_UCHAR, Kinds = domain
// domain list, and per frame f (Seq_Frame%04d_, the number wider from frame 10000 on):
//   <Name>Transform          the 16 numbers of every transform, row by row
//   <Name>TransformStatus    OK or INVALID (PlusPose::valid)
//   Timestamp                the frame's timestamp_s
//   ImageStatus              OK (every written image is valid)
// Numbers are written in the shortest form that reads back to the same double
// (std::to_chars), so matrices and timestamps round-trip exactly. The frames' own
// image_to_reference_mm and pose_valid are not written: give them as a transform (e.g.
// "ImageToReference") to keep them.
struct PlusSequenceWriteOptions {
  bool compress = true;                  // CompressedData = True: one zlib stream of the pixels, CompressedDataSize bytes
  std::string image_orientation = "MF";  // UltrasoundImageOrientation; "" writes none
  std::string image_type = "";           // UltrasoundImageType (BRIGHTNESS, ...); "" writes none
};

// Throws std::invalid_argument naming the problem (no frames, frames of different sizes or
// with other than columns * rows pixels, a transform name other than letters, digits and
// '_', a transform without one pose per frame, a non-finite number, an orientation or type
// with a line break) and std::runtime_error naming the file when it cannot be written.
void write_plus_sequence(const std::string& path, const std::vector<TrackedFrame>& frames, const PlusTransforms& transforms,
                         const PlusSequenceWriteOptions& options = {});

}  // namespace brainshift
