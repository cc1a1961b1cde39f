// ITK translation unit: includes no core/ header that pulls in Eigen (DESIGN.md section 3).
#include "imaging/image_io.h"

#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageFileWriter.h>
#include <itkImageIOBase.h>
#include <itkImageIOFactory.h>
#include <itkMetaImageIOFactory.h>
#include <itkNiftiImageIOFactory.h>
#include <itkNrrdImageIOFactory.h>
#include <itkVector.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace brainshift {
namespace {

constexpr unsigned kDim = 3;
using ItkScalarImage = itk::Image<float, kDim>;
using ItkLabelImage = itk::Image<std::uint16_t, kDim>;
using ItkDoubleImage = itk::Image<double, kDim>;
using ItkVectorImage = itk::Image<itk::Vector<float, 3>, kDim>;

// RAS <-> LPS: p_ras = F p_lps with F = diag(-1, -1, 1) (its own inverse).
constexpr std::array<double, 3> kLpsToRas{-1.0, -1.0, 1.0};

void register_io_factories() {
  static std::once_flag once;
  std::call_once(once, [] {
    itk::NiftiImageIOFactory::RegisterOneFactory();
    itk::NrrdImageIOFactory::RegisterOneFactory();
    itk::MetaImageIOFactory::RegisterOneFactory();
  });
}

std::string lower_case(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

struct FileFormat {
  bool compress = false;
};

// The format of `path` from its extension (case-insensitive), or an error.
FileFormat file_format(const std::string& path) {
  const std::string lower = lower_case(path);
  auto ends_with = [&](const std::string& suffix) {
    return lower.size() > suffix.size() && lower.compare(lower.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (ends_with(".nii.gz") || ends_with(".nrrd") || ends_with(".mha")) return {true};
  if (ends_with(".nii") || ends_with(".nhdr") || ends_with(".mhd")) return {false};
  throw std::runtime_error("image file '" + path +
                           "': unsupported extension (expected .nii, .nii.gz, .nrrd, .nhdr, .mha or .mhd)");
}

[[noreturn]] void fail(const std::string& path, const std::string& problem) {
  throw std::runtime_error("image file '" + path + "': " + problem);
}

enum class NiftiKind { kNone, kPlain, kGzip };

NiftiKind nifti_kind(const std::string& path) {
  const std::string lower = lower_case(path);
  if (lower.ends_with(".nii")) return NiftiKind::kPlain;
  if (lower.ends_with(".nii.gz")) return NiftiKind::kGzip;
  return NiftiKind::kNone;
}

// vox_offset of a NIfTI header (bytes 108-111 as float32 in NIfTI-1, 168-175 as int64 in
// NIfTI-2; either byte order).
double nifti_vox_offset(const std::string& path, const std::array<unsigned char, 176>& header) {
  auto field = [&](std::size_t offset, std::size_t bytes, bool swapped) {
    std::array<unsigned char, 8> b{};
    std::memcpy(b.data(), header.data() + offset, bytes);
    if (swapped) std::reverse(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(bytes));
    return b;
  };
  for (bool swapped : {false, true}) {
    std::int32_t sizeof_hdr = 0;
    std::memcpy(&sizeof_hdr, field(0, 4, swapped).data(), 4);
    if (sizeof_hdr == 348) {
      float f = 0;
      std::memcpy(&f, field(108, 4, swapped).data(), 4);
      return f;
    }
    if (sizeof_hdr == 540) {
      std::int64_t n = 0;
      std::memcpy(&n, field(168, 8, swapped).data(), 8);
      return static_cast<double>(n);
    }
  }
  fail(path, "not a NIfTI-1 or NIfTI-2 header");
}

// ITK's NIfTI reader and writer report short reads and failed writes on stderr only, so
// NIfTI files are checked here: the (uncompressed) stream must hold at least vox_offset +
// the voxel bytes. For .nii.gz the gzip trailer's ISIZE (uncompressed size mod 2^32)
// answers at no cost; only when it disagrees (truncated file, or a multi-member gzip) is
// the stream decompressed and counted.
void check_nifti_size(const std::string& path, std::uint64_t data_bytes) {
  const NiftiKind kind = nifti_kind(path);
  if (kind == NiftiKind::kNone) return;
  std::array<unsigned char, 176> header{};
  std::uint64_t stream_bytes = 0;
  double vox_offset = 0;
  auto truncated = [&] {
    return static_cast<double>(stream_bytes) < vox_offset + static_cast<double>(data_bytes);
  };
  std::error_code ec;
  if (kind == NiftiKind::kPlain) {
    std::ifstream in(path, std::ios::binary);
    in.read(reinterpret_cast<char*>(header.data()), header.size());
    vox_offset = nifti_vox_offset(path, header);
    stream_bytes = std::filesystem::file_size(path, ec);
    if (ec) fail(path, "cannot determine the file size: " + ec.message());
  } else {
    gzFile gz = gzopen(path.c_str(), "rb");
    if (!gz) fail(path, "cannot open the gzip stream");
    const int got = gzread(gz, header.data(), static_cast<unsigned>(header.size()));
    gzclose(gz);
    if (got < static_cast<int>(header.size())) fail(path, "truncated file: the NIfTI header is incomplete");
    vox_offset = nifti_vox_offset(path, header);
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    std::array<unsigned char, 4> isize{};
    in.seekg(-4, std::ios::end);
    in.read(reinterpret_cast<char*>(isize.data()), 4);
    stream_bytes = std::uint64_t{isize[0]} | std::uint64_t{isize[1]} << 8 | std::uint64_t{isize[2]} << 16 |
                   std::uint64_t{isize[3]} << 24;
    const std::uint64_t expected = static_cast<std::uint64_t>(vox_offset) + data_bytes;
    if (stream_bytes != (expected & 0xffffffffu)) {
      gz = gzopen(path.c_str(), "rb");
      std::vector<char> buffer(1 << 20);
      stream_bytes = 0;
      for (int n; (n = gzread(gz, buffer.data(), static_cast<unsigned>(buffer.size()))) > 0;)
        stream_bytes += static_cast<std::uint64_t>(n);
      gzclose(gz);
    } else {
      stream_bytes = expected;
    }
  }
  if (truncated()) {
    std::ostringstream s;
    s << "truncated file: " << stream_bytes << (kind == NiftiKind::kGzip ? " uncompressed" : "")
      << " bytes, the header announces " << vox_offset << " + " << data_bytes << " bytes of voxel data";
    fail(path, s.str());
  }
}

// ITK's MetaImage reader inflates a short compressed stream without complaint: check that
// the data (after the header in .mha, ElementDataFile = LOCAL; in the named file for .mhd)
// holds CompressedDataSize bytes when compressed, the voxel bytes otherwise. Lists and
// file patterns of slices are left to ITK.
void check_metaimage_size(const std::string& path, std::uint64_t data_bytes) {
  std::ifstream in(path, std::ios::binary);
  std::string line, data_file;
  bool compressed = false;
  std::uint64_t compressed_bytes = 0;
  while (data_file.empty() && std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    auto trim = [](std::string t) {
      const auto b = t.find_first_not_of(" \t\r"), e = t.find_last_not_of(" \t\r");
      return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
    };
    const std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
    if (key == "CompressedData") compressed = value == "True" || value == "true";
    if (key == "CompressedDataSize") compressed_bytes = std::stoull(value);
    if (key == "ElementDataFile") data_file = value;
  }
  const std::uint64_t needed = compressed ? compressed_bytes : data_bytes;
  if (data_file.empty() || (compressed && compressed_bytes == 0)) return;
  std::uint64_t available = 0;
  std::error_code ec;
  std::string where;
  if (data_file == "LOCAL") {
    const auto header_end = static_cast<std::uint64_t>(in.tellg());
    available = std::filesystem::file_size(path, ec) - header_end;
    where = "after the header";
  } else if (data_file.find(' ') == std::string::npos && data_file.find('%') == std::string::npos &&
             data_file != "LIST") {
    const std::filesystem::path file = std::filesystem::path(path).parent_path() / data_file;
    available = std::filesystem::file_size(file, ec);
    where = "in " + file.string();
    if (ec) fail(path, "cannot open its data file " + file.string());
  } else {
    return;
  }
  if (available < needed) {
    std::ostringstream s;
    s << "truncated file: " << available << " bytes of data " << where << ", the header announces " << needed
      << (compressed ? " compressed" : "");
    fail(path, s.str());
  }
}

// Opens `path` for reading and reads its header; checks it is a 3D image with
// `components` components per voxel.
itk::ImageIOBase::Pointer open_for_reading(const std::string& path, unsigned components, const char* what) {
  register_io_factories();
  file_format(path);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail(path, "no such file");
  itk::ImageIOBase::Pointer io =
      itk::ImageIOFactory::CreateImageIO(path.c_str(), itk::IOFileModeEnum::ReadMode);
  if (!io) fail(path, "not a NIfTI, NRRD or MetaImage image (no reader accepts its content)");
  io->SetFileName(path);
  try {
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    fail(path, std::string("cannot read the image header: ") + e.GetDescription());
  }
  const unsigned dims = io->GetNumberOfDimensions();
  bool extra_dims_are_one = true;
  for (unsigned d = kDim; d < dims; ++d) extra_dims_are_one = extra_dims_are_one && io->GetDimensions(d) == 1;
  if (dims < kDim || !extra_dims_are_one) {
    std::ostringstream s;
    s << "is a " << dims << "D image, expected a 3D volume";
    fail(path, s.str());
  }
  const auto pixel = io->GetPixelType();
  if (io->GetNumberOfComponents() != components || pixel == itk::IOPixelEnum::RGB ||
      pixel == itk::IOPixelEnum::RGBA || pixel == itk::IOPixelEnum::COMPLEX) {
    std::ostringstream s;
    s << "pixel type " << itk::ImageIOBase::GetPixelTypeAsString(pixel) << " with "
      << io->GetNumberOfComponents() << " component(s) of "
      << itk::ImageIOBase::GetComponentTypeAsString(io->GetComponentType()) << ", expected " << what;
    fail(path, s.str());
  }
  check_nifti_size(path, io->GetImageSizeInBytes());
  if (lower_case(path).ends_with(".mha") || lower_case(path).ends_with(".mhd"))
    check_metaimage_size(path, io->GetImageSizeInBytes());
  return io;
}

template <typename ImageT>
typename ImageT::Pointer read_image(const std::string& path, itk::ImageIOBase* io) {
  auto reader = itk::ImageFileReader<ImageT>::New();
  reader->SetFileName(path);
  reader->SetImageIO(io);
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    fail(path, std::string("cannot read the voxel data (truncated or corrupt file?): ") + e.GetDescription());
  }
  return reader->GetOutput();
}

// X_ras_ijk = F [D diag(spacing) | origin] from the LPS geometry of an ITK image.
template <typename T, typename ImageT>
Volume<T> volume_geometry(const ImageT& image) {
  Volume<T> v;
  const auto size = image.GetLargestPossibleRegion().GetSize();
  const auto& direction = image.GetDirection();
  const auto& spacing = image.GetSpacing();
  const auto& origin = image.GetOrigin();
  for (unsigned r = 0; r < kDim; ++r) {
    v.size[r] = static_cast<std::int64_t>(size[r]);
    for (unsigned c = 0; c < kDim; ++c) v.X_ras_ijk[4 * r + c] = kLpsToRas[r] * direction[r][c] * spacing[c];
    v.X_ras_ijk[4 * r + 3] = kLpsToRas[r] * origin[r];
  }
  v.X_ras_ijk[12] = v.X_ras_ijk[13] = v.X_ras_ijk[14] = 0.0;
  v.X_ras_ijk[15] = 1.0;
  v.voxels.resize(static_cast<std::size_t>(v.voxel_count()));
  return v;
}

// An ITK image with the geometry of `v` (LPS), buffer allocated, not filled.
template <typename ImageT, typename T>
typename ImageT::Pointer itk_image_like(const std::string& path, const Volume<T>& v) {
  std::ostringstream problem;
  for (int d = 0; d < 3; ++d)
    if (v.size[d] <= 0) problem << "size[" << d << "] = " << v.size[d] << " is not positive; ";
  if (problem.str().empty() && v.voxels.size() != static_cast<std::size_t>(v.voxel_count()))
    problem << "holds " << v.voxels.size() << " voxels, size says " << v.voxel_count() << "; ";
  const auto& X = v.X_ras_ijk;
  if (X[12] != 0 || X[13] != 0 || X[14] != 0 || X[15] != 1) problem << "X_ras_ijk last row is not (0, 0, 0, 1); ";
  typename ImageT::SpacingType spacing;
  typename ImageT::DirectionType direction;
  typename ImageT::PointType origin;
  for (unsigned c = 0; c < kDim; ++c) {
    double norm2 = 0;
    for (unsigned r = 0; r < kDim; ++r) norm2 += X[4 * r + c] * X[4 * r + c];
    spacing[c] = std::sqrt(norm2);
    if (!(spacing[c] > 0) || !std::isfinite(spacing[c])) {
      problem << "X_ras_ijk column " << c << " has length " << spacing[c] << " (spacing must be > 0); ";
      spacing[c] = 1;
    }
    for (unsigned r = 0; r < kDim; ++r) direction[r][c] = kLpsToRas[r] * X[4 * r + c] / spacing[c];
  }
  for (unsigned r = 0; r < kDim; ++r) origin[r] = kLpsToRas[r] * X[4 * r + 3];
  for (unsigned a = 0; a < kDim; ++a)
    for (unsigned b = a + 1; b < kDim; ++b) {
      double dot = 0;
      for (unsigned r = 0; r < kDim; ++r) dot += direction[r][a] * direction[r][b];
      if (std::abs(dot) > 1e-4) {
        problem << "X_ras_ijk columns " << a << " and " << b << " are not orthogonal (cosine " << dot
                << "): a sheared grid cannot be stored; ";
      }
    }
  if (!problem.str().empty()) throw std::invalid_argument("cannot write '" + path + "': " + problem.str());
  auto image = ImageT::New();
  typename ImageT::SizeType size;
  for (unsigned d = 0; d < kDim; ++d) size[d] = static_cast<itk::SizeValueType>(v.size[d]);
  image->SetRegions(typename ImageT::RegionType(size));
  image->SetSpacing(spacing);
  image->SetDirection(direction);
  image->SetOrigin(origin);
  image->Allocate();
  return image;
}

template <typename ImageT>
void write_image(const std::string& path, const ImageT* image) {
  const FileFormat format = file_format(path);
  register_io_factories();
  auto writer = itk::ImageFileWriter<ImageT>::New();
  writer->SetFileName(path);
  writer->SetInput(image);
  writer->SetUseCompression(format.compress);
  const std::filesystem::path parent = std::filesystem::absolute(path).parent_path();
  std::error_code ec;
  if (!std::filesystem::is_directory(parent, ec)) fail(path, "cannot write: no directory " + parent.string());
  try {
    writer->Update();
  } catch (const itk::ExceptionObject& e) {
    fail(path, std::string("cannot write: ") + e.GetDescription());
  }
  // The NIfTI writer reports failures on stderr only: check what reached the disk.
  if (!std::filesystem::is_regular_file(path, ec)) fail(path, "cannot write: no file after writing");
  check_nifti_size(path, image->GetLargestPossibleRegion().GetNumberOfPixels() * sizeof(typename ImageT::PixelType));
}

}  // namespace

ScalarVolume read_scalar_volume(const std::string& path) {
  auto io = open_for_reading(path, 1, "a scalar image");
  auto image = read_image<ItkScalarImage>(path, io);
  ScalarVolume v = volume_geometry<float>(*image);
  std::copy_n(image->GetBufferPointer(), v.voxels.size(), v.voxels.begin());
  return v;
}

LabelVolume read_label_volume(const std::string& path) {
  auto io = open_for_reading(path, 1, "a scalar label image");
  // Read as double (exact for every integer type up to 2^53) to check each value
  // before narrowing to uint16.
  auto image = read_image<ItkDoubleImage>(path, io);
  LabelVolume v = volume_geometry<std::uint16_t>(*image);
  const double* in = image->GetBufferPointer();
  for (std::size_t n = 0; n < v.voxels.size(); ++n) {
    const double value = in[n];
    if (!(value >= 0 && value <= 65535 && value == std::floor(value))) {
      const auto i = static_cast<std::int64_t>(n) % v.size[0];
      const auto j = static_cast<std::int64_t>(n) / v.size[0] % v.size[1];
      const auto k = static_cast<std::int64_t>(n) / (v.size[0] * v.size[1]);
      std::ostringstream s;
      s << "voxel (" << i << ", " << j << ", " << k << ") has value " << value
        << ", not a label (an integer in [0, 65535]); pixel type "
        << itk::ImageIOBase::GetComponentTypeAsString(io->GetComponentType());
      fail(path, s.str());
    }
    v.voxels[n] = static_cast<std::uint16_t>(value);
  }
  return v;
}

std::string to_string(ComponentFrame frame) { return frame == ComponentFrame::kLps ? "LPS" : "RAS"; }

ComponentFrame parse_component_frame(const std::string& text, const std::string& context) {
  if (text == "LPS") return ComponentFrame::kLps;
  if (text == "RAS") return ComponentFrame::kRas;
  throw std::invalid_argument(context + ": component frame '" + text + "' is neither LPS nor RAS");
}

VectorVolume read_vector_volume(const std::string& path, ComponentFrame components) {
  auto io = open_for_reading(path, 3, "a 3-component displacement vector");
  auto image = read_image<ItkVectorImage>(path, io);
  VectorVolume v = volume_geometry<std::array<float, 3>>(*image);
  const auto* in = image->GetBufferPointer();
  for (std::size_t n = 0; n < v.voxels.size(); ++n)
    for (int c = 0; c < 3; ++c) {
      const double to_ras = components == ComponentFrame::kLps ? kLpsToRas[c] : 1.0;
      v.voxels[n][c] = static_cast<float>(to_ras * in[n][c]);
    }
  return v;
}

void write_volume(const std::string& path, const ScalarVolume& volume) {
  file_format(path);
  auto image = itk_image_like<ItkScalarImage>(path, volume);
  std::copy(volume.voxels.begin(), volume.voxels.end(), image->GetBufferPointer());
  write_image(path, image.GetPointer());
}

void write_volume(const std::string& path, const LabelVolume& volume) {
  file_format(path);
  auto image = itk_image_like<ItkLabelImage>(path, volume);
  std::copy(volume.voxels.begin(), volume.voxels.end(), image->GetBufferPointer());
  write_image(path, image.GetPointer());
}

void write_volume(const std::string& path, const VectorVolume& volume) {
  file_format(path);
  auto image = itk_image_like<ItkVectorImage>(path, volume);
  auto* out = image->GetBufferPointer();
  for (std::size_t n = 0; n < volume.voxels.size(); ++n)
    for (int c = 0; c < 3; ++c) out[n][c] = static_cast<float>(kLpsToRas[c]) * volume.voxels[n][c];
  write_image(path, image.GetPointer());
}

}  // namespace brainshift
