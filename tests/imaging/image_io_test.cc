// Volume I/O: round trips for every format and pixel kind on an oblique grid, the LPS/RAS
// conversion against hand-written MetaImage headers, and every error path.
#include "imaging/image_io.h"

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace fs = std::filesystem;
using namespace brainshift;

namespace {

fs::path test_dir() {
  const fs::path dir = fs::path(BRAINSHIFT_TEST_TMP) / "image_io";
  fs::create_directories(dir);
  return dir;
}

std::string temp_path(const std::string& name) { return (test_dir() / name).string(); }

// Index-to-RAS of an oblique grid: rotation about (1, 2, 3)/|.| by 0.5 rad, spacing
// (0.7, 0.9, 1.3) mm, origin (10, -20, 30) mm.
std::array<double, 16> oblique_X_ras_ijk() {
  const double a[3] = {1 / std::sqrt(14.0), 2 / std::sqrt(14.0), 3 / std::sqrt(14.0)};
  const double t = 0.5, c = std::cos(t), s = std::sin(t);
  const double R[3][3] = {
      {c + a[0] * a[0] * (1 - c), a[0] * a[1] * (1 - c) - a[2] * s, a[0] * a[2] * (1 - c) + a[1] * s},
      {a[1] * a[0] * (1 - c) + a[2] * s, c + a[1] * a[1] * (1 - c), a[1] * a[2] * (1 - c) - a[0] * s},
      {a[2] * a[0] * (1 - c) - a[1] * s, a[2] * a[1] * (1 - c) + a[0] * s, c + a[2] * a[2] * (1 - c)}};
  const double spacing[3] = {0.7, 0.9, 1.3}, origin[3] = {10, -20, 30};
  std::array<double, 16> X{};
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) X[4 * r + col] = R[r][col] * spacing[col];
    X[4 * r + 3] = origin[r];
  }
  X[15] = 1;
  return X;
}

template <typename T>
void require_same_geometry(const Volume<T>& a, const Volume<T>& b) {
  REQUIRE(a.size == b.size);
  // NIfTI stores the geometry in float32 (quaternion + offsets): 1e-4 mm is ~10x its
  // rounding on these magnitudes.
  for (int n = 0; n < 16; ++n) REQUIRE(a.X_ras_ijk[n] == Approx(b.X_ras_ijk[n]).margin(1e-4));
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

void write_floats(const std::string& path, const std::vector<float>& values) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(float)));
}

std::vector<float> read_floats(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<float> values(bytes.size() / sizeof(float));
  std::memcpy(values.data(), bytes.data(), values.size() * sizeof(float));
  return values;
}

// A MetaImage header by hand: identity direction, LPS offset (10, 20, 30), spacing (1, 2, 3).
std::string hand_mhd(const std::string& raw, int ndims, int components, const char* dimsize) {
  std::ostringstream s;
  s << "ObjectType = Image\nNDims = " << ndims << "\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
    << "CompressedData = False\n";
  if (ndims == 3) s << "TransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = 10 20 30\nElementSpacing = 1 2 3\n";
  else s << "TransformMatrix = 1 0 0 1\nOffset = 10 20\nElementSpacing = 1 2\n";
  s << "DimSize = " << dimsize << "\n";
  if (components > 1) s << "ElementNumberOfChannels = " << components << "\n";
  s << "ElementType = MET_FLOAT\nElementDataFile = " << raw << "\n";
  return s.str();
}

const char* const kExtensions[] = {".nii", ".nii.gz", ".nrrd", ".nhdr", ".mha", ".mhd"};

}  // namespace

TEST_CASE("scalar volumes round-trip values and oblique geometry in every format", "[image_io]") {
  const std::string ext = GENERATE(values<std::string>({".nii", ".nii.gz", ".nrrd", ".nhdr", ".mha", ".mhd"}));
  CAPTURE(ext);
  ScalarVolume v = make_volume<float>({5, 4, 3}, oblique_X_ras_ijk());
  std::mt19937_64 rng(7);
  std::normal_distribution<float> value(0.f, 100.f);
  for (auto& x : v.voxels) x = value(rng);
  const std::string path = temp_path("scalar_" + ext.substr(1) + ext);  // own .raw per format
  write_volume(path, v);
  const ScalarVolume back = read_scalar_volume(path);
  require_same_geometry(back, v);
  REQUIRE(back.voxels == v.voxels);
}

TEST_CASE("label volumes round-trip the full uint16 range in every format", "[image_io]") {
  const std::string ext = GENERATE(values<std::string>({".nii", ".nii.gz", ".nrrd", ".nhdr", ".mha", ".mhd"}));
  CAPTURE(ext);
  LabelVolume v = make_volume<std::uint16_t>({4, 3, 6}, oblique_X_ras_ijk());
  for (std::size_t n = 0; n < v.voxels.size(); ++n) v.voxels[n] = static_cast<std::uint16_t>(n * 997 % 65536);
  v.voxels[0] = 0;
  v.voxels[1] = 65535;
  const std::string path = temp_path("label_" + ext.substr(1) + ext);  // own .raw per format
  write_volume(path, v);
  const LabelVolume back = read_label_volume(path);
  require_same_geometry(back, v);
  REQUIRE(back.voxels == v.voxels);
}

TEST_CASE("displacement fields round-trip RAS components in every format", "[image_io]") {
  const std::string ext = GENERATE(values<std::string>({".nii", ".nii.gz", ".nrrd", ".nhdr", ".mha", ".mhd"}));
  CAPTURE(ext);
  VectorVolume v = make_volume<std::array<float, 3>>({3, 5, 4}, oblique_X_ras_ijk());
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> value(-10.f, 10.f);
  for (auto& u : v.voxels) u = {value(rng), value(rng), value(rng)};
  const std::string path = temp_path("field_" + ext.substr(1) + ext);  // own .raw per format
  write_volume(path, v);
  const VectorVolume back = read_vector_volume(path);
  require_same_geometry(back, v);
  REQUIRE(back.voxels == v.voxels);
}

TEST_CASE("scalar volumes can be read from any file holding a label map", "[image_io]") {
  LabelVolume labels = make_volume<std::uint16_t>({2, 2, 2}, oblique_X_ras_ijk(), 42);
  const std::string path = temp_path("labels_as_scalars.nrrd");
  write_volume(path, labels);
  const ScalarVolume v = read_scalar_volume(path);
  for (float x : v.voxels) REQUIRE(x == 42.f);
}

TEST_CASE("reading converts a hand-written LPS header to RAS", "[image_io]") {
  // Header: LPS origin (10, 20, 30), identity direction, spacing (1, 2, 3). Voxel (1, 1, 1)
  // is at LPS (10 + 1, 20 + 2, 30 + 3) = (11, 22, 33), i.e. RAS (-11, -22, 33).
  write_floats(temp_path("hand.raw"), {0, 1, 2, 3, 4, 5, 6, 7});
  write_text(temp_path("hand.mhd"), hand_mhd("hand.raw", 3, 1, "2 2 2"));
  const ScalarVolume v = read_scalar_volume(temp_path("hand.mhd"));
  const auto p_ras = v.ras_of_index(1, 1, 1);
  REQUIRE(p_ras[0] == Approx(-11));
  REQUIRE(p_ras[1] == Approx(-22));
  REQUIRE(p_ras[2] == Approx(33));
  REQUIRE(v.at(1, 0, 0) == 1.f);  // i fastest
  REQUIRE(v.at(0, 1, 0) == 2.f);
  REQUIRE(v.at(0, 0, 1) == 4.f);
}

TEST_CASE("writing stores LPS origin and direction", "[image_io]") {
  // RAS origin (1, 2, 3) and RAS axis i = +R, j = +A, k = +S are LPS origin (-1, -2, 3)
  // and direction diag(-1, -1, 1).
  ScalarVolume v = make_volume<float>({2, 2, 2}, {0.5, 0, 0, 1, 0, 0.5, 0, 2, 0, 0, 2, 3, 0, 0, 0, 1});
  const std::string path = temp_path("lps_header.mhd");
  write_volume(path, v);
  std::ifstream in(path);
  std::string header((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CAPTURE(header);
  REQUIRE(header.find("Offset = -1 -2 3") != std::string::npos);
  REQUIRE(header.find("TransformMatrix = -1 0 0 0 -1 0 0 0 1") != std::string::npos);
  REQUIRE(header.find("ElementSpacing = 0.5 0.5 2") != std::string::npos);
}

TEST_CASE("displacement components are negated in x and y on disk", "[image_io]") {
  VectorVolume v = make_volume<std::array<float, 3>>({1, 1, 2}, oblique_X_ras_ijk());
  v.voxels = {{1.f, 2.f, 3.f}, {-4.f, 5.f, -6.f}};
  write_volume(temp_path("sign.mhd"), v);
  REQUIRE(read_floats(temp_path("sign.raw")) == std::vector<float>{-1, -2, 3, 4, -5, -6});
  // And a field written by another program in LPS reads as RAS.
  write_floats(temp_path("lps_field.raw"), {1, 2, 3});
  write_text(temp_path("lps_field.mhd"), hand_mhd("lps_field.raw", 3, 3, "1 1 1"));
  const VectorVolume u = read_vector_volume(temp_path("lps_field.mhd"));
  REQUIRE(u.voxels[0] == std::array<float, 3>{-1, -2, 3});
}

// A NIfTI-1 vector field written byte by byte from the specification (nifti1.h): a
// 348-byte header, 4 extension bytes, then float32 data with the component dimension
// (dim[5] = 3) slowest. sform = identity (RAS mm), intent NIFTI_INTENT_VECTOR (1007).
void write_hand_nifti_vector(const std::string& path, int n, const std::vector<std::array<float, 3>>& voxels) {
  std::vector<char> h(352, 0);
  const auto put_i32 = [&](int offset, std::int32_t v) { std::memcpy(&h[offset], &v, 4); };
  const auto put_i16 = [&](int offset, std::int16_t v) { std::memcpy(&h[offset], &v, 2); };
  const auto put_f32 = [&](int offset, float v) { std::memcpy(&h[offset], &v, 4); };
  put_i32(0, 348);  // sizeof_hdr
  const std::int16_t side = static_cast<std::int16_t>(n);  // n x n x n voxels
  const std::int16_t dims[8] = {5, side, side, side, 1, 3, 1, 1};
  for (int d = 0; d < 8; ++d) put_i16(40 + 2 * d, dims[d]);
  put_i16(68, 1007);  // intent_code: vector
  put_i16(70, 16);    // datatype: float32
  put_i16(72, 32);    // bitpix
  for (int d = 0; d < 8; ++d) put_f32(76 + 4 * d, 1.0f);  // pixdim (pixdim[0] = qfac)
  put_f32(108, 352.0f);  // vox_offset
  put_f32(112, 1.0f);    // scl_slope
  h[123] = 2;            // xyzt_units: mm
  put_i16(252, 0);       // qform_code
  put_i16(254, 1);       // sform_code: scanner (RAS)
  const float srow[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) put_f32(280 + 16 * r + 4 * c, srow[r][c]);
  std::memcpy(&h[344], "n+1", 4);
  std::ofstream out(path, std::ios::binary);
  out.write(h.data(), static_cast<std::streamsize>(h.size()));
  for (int c = 0; c < 3; ++c)
    for (const auto& v : voxels) out.write(reinterpret_cast<const char*>(&v[c]), 4);
}

TEST_CASE("a hand-written NIfTI vector field reads in the component frame it is said to have", "[image_io]") {
  const std::string path = temp_path("hand_vector.nii");
  std::vector<std::array<float, 3>> voxels(8, {0.f, 0.f, 0.f});
  voxels[0] = {1.f, 2.f, 3.f};
  voxels[1] = {-4.f, 5.f, 6.f};
  write_hand_nifti_vector(path, 2, voxels);
  const VectorVolume lps = read_vector_volume(path, ComponentFrame::kLps);
  REQUIRE(lps.voxels.size() == 8);
  CHECK(lps.voxels[0] == std::array<float, 3>{-1, -2, 3});
  CHECK(lps.voxels[1] == std::array<float, 3>{4, -5, 6});
  const VectorVolume ras = read_vector_volume(path, ComponentFrame::kRas);
  CHECK(ras.voxels[0] == std::array<float, 3>{1, 2, 3});
  CHECK(ras.voxels[1] == std::array<float, 3>{-4, 5, 6});
  // The geometry is the sform's RAS, whatever the component frame.
  const auto p = ras.ras_of_index(1, 0, 0);
  CHECK(p[0] == Approx(1));
  CHECK(p[1] == Approx(0));
  CHECK(p[2] == Approx(0));
}

TEST_CASE("a written NIfTI displacement field holds LPS components, read back byte by byte", "[image_io]") {
  VectorVolume v = make_volume<std::array<float, 3>>({2, 1, 1}, oblique_X_ras_ijk());
  v.voxels = {{1.f, 2.f, 3.f}, {-4.f, 5.f, -6.f}};
  const std::string path = temp_path("written_vector.nii");
  write_volume(path, v);
  std::ifstream in(path, std::ios::binary);
  std::vector<char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  REQUIRE(bytes.size() >= 352 + 6 * 4);
  std::int16_t dim[8], datatype = 0;
  float vox_offset = 0;
  std::memcpy(dim, &bytes[40], sizeof dim);
  std::memcpy(&datatype, &bytes[70], 2);
  std::memcpy(&vox_offset, &bytes[108], 4);
  CHECK(dim[0] == 5);
  CHECK(dim[1] == 2);
  CHECK(dim[5] == 3);
  CHECK(datatype == 16);
  std::vector<float> data(6);
  std::memcpy(data.data(), &bytes[static_cast<std::size_t>(vox_offset)], 6 * 4);
  // Component-major: x of both voxels, then y, then z; x and y negated (LPS).
  CHECK(data == std::vector<float>{-1, 4, -2, -5, 3, -6});
  CHECK_THROWS_WITH(parse_component_frame("ras", "case.json"),
                    Catch::Contains("case.json: component frame 'ras' is neither LPS nor RAS"));
}

TEST_CASE("reading errors name the file and the problem", "[image_io]") {
  auto require_error = [](auto&& read, const std::string& path, const std::string& problem) {
    try {
      read(path);
      FAIL("no exception for " << path);
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      CAPTURE(what);
      REQUIRE(what.find(path) != std::string::npos);
      REQUIRE(what.find(problem) != std::string::npos);
    }
  };
  auto scalar = [](const std::string& p) { return read_scalar_volume(p); };
  auto label = [](const std::string& p) { return read_label_volume(p); };
  auto vector = [](const std::string& p) { return read_vector_volume(p); };

  SECTION("missing file") { require_error(scalar, temp_path("does_not_exist.nii.gz"), "no such file"); }
  SECTION("unsupported extension") {
    write_text(temp_path("image.png"), "x");
    require_error(scalar, temp_path("image.png"), "unsupported extension");
  }
  SECTION("not an image") {
    write_text(temp_path("text.nii"), std::string(400, 'x'));
    require_error(scalar, temp_path("text.nii"), "not a NIfTI, NRRD or MetaImage image");
    write_text(temp_path("text.nrrd"), "hello\n");
    require_error(scalar, temp_path("text.nrrd"), "not a NIfTI, NRRD or MetaImage image");
  }
  SECTION("truncated file") {
    ScalarVolume v = make_volume<float>({20, 20, 20}, oblique_X_ras_ijk(), 1.f);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<float> value(0.f, 1.f);
    for (auto& x : v.voxels) x = value(rng);  // incompressible, so truncation bites the data
    for (const char* ext : {".nii", ".nii.gz", ".nrrd", ".mha"}) {
      const std::string path = temp_path(std::string("truncated") + ext);
      write_volume(path, v);
      fs::resize_file(path, fs::file_size(path) / 2);
      require_error(scalar, path, "truncated");
    }
    for (const char* stem : {"detached.nhdr", "detached.mhd"}) {
      const std::string path = temp_path(stem);
      write_volume(path, v);
      const fs::path data = fs::path(path).replace_extension(std::string(stem).ends_with("nhdr") ? ".raw" : ".raw");
      REQUIRE(fs::exists(data));
      fs::resize_file(data, fs::file_size(data) - 8);
      require_error(scalar, path, "truncated");
    }
  }
  SECTION("2D image") {
    write_floats(temp_path("flat.raw"), {0, 1, 2, 3});
    write_text(temp_path("flat.mhd"), hand_mhd("flat.raw", 2, 1, "2 2"));
    require_error(scalar, temp_path("flat.mhd"), "is a 2D image");
  }
  SECTION("wrong number of components") {
    VectorVolume field = make_volume<std::array<float, 3>>({2, 2, 2}, oblique_X_ras_ijk());
    write_volume(temp_path("field_as_scalar.nrrd"), field);
    require_error(scalar, temp_path("field_as_scalar.nrrd"), "expected a scalar image");
    require_error(label, temp_path("field_as_scalar.nrrd"), "expected a scalar label image");
    ScalarVolume v = make_volume<float>({2, 2, 2}, oblique_X_ras_ijk());
    write_volume(temp_path("scalar_as_field.nrrd"), v);
    require_error(vector, temp_path("scalar_as_field.nrrd"), "expected a 3-component displacement vector");
  }
  SECTION("labels that are not integers in [0, 65535]") {
    for (float bad : {3.5f, -1.f, 70000.f}) {
      CAPTURE(bad);
      ScalarVolume v = make_volume<float>({3, 3, 3}, oblique_X_ras_ijk(), 2.f);
      v.at(1, 2, 0) = bad;
      write_volume(temp_path("bad_labels.nii.gz"), v);
      require_error(label, temp_path("bad_labels.nii.gz"), "voxel (1, 2, 0) has value");
    }
  }
}

TEST_CASE("writing refuses unsupported extensions and malformed volumes", "[image_io]") {
  ScalarVolume v = make_volume<float>({2, 2, 2}, oblique_X_ras_ijk());
  REQUIRE_THROWS_WITH(write_volume(temp_path("out.tif"), v), Catch::Contains("unsupported extension"));
  ScalarVolume sheared = v;
  sheared.X_ras_ijk[1] = 0.3;  // j axis leans on i
  REQUIRE_THROWS_AS(write_volume(temp_path("sheared.nii"), sheared), std::invalid_argument);
  REQUIRE_THROWS_WITH(write_volume(temp_path("sheared.nii"), sheared), Catch::Contains("not orthogonal"));
  ScalarVolume short_buffer = v;
  short_buffer.voxels.pop_back();
  REQUIRE_THROWS_WITH(write_volume(temp_path("short.nii"), short_buffer), Catch::Contains("holds 7 voxels"));
  ScalarVolume flat = v;
  for (int r = 0; r < 3; ++r) flat.X_ras_ijk[4 * r + 2] = 0;  // zero spacing along k
  REQUIRE_THROWS_WITH(write_volume(temp_path("flat.nii"), flat), Catch::Contains("spacing must be > 0"));
  REQUIRE_THROWS_WITH(write_volume((test_dir() / "no_such_dir" / "x.nii").string(), v),
                      Catch::Contains("cannot write"));
}
