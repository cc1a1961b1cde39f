#include "preop/model_bundle.h"

#include "core/version.h"

#include <nlohmann/json.hpp>
#include <openssl/evp.h>

#include <fcntl.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

constexpr char kMagic[16] = "BRAINSHIFTMODEL";
constexpr std::size_t kPreambleBytes = 16 + 4 + 4 + 8;
constexpr std::size_t kDigestBytes = 32;

std::string to_hex(const unsigned char* digest, std::size_t n) {
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += hex[digest[i] >> 4];
    s += hex[digest[i] & 15];
  }
  return s;
}

// SHA-256 over bytes given piece by piece (OpenSSL EVP).
class Sha256 {
 public:
  Sha256() : context_(EVP_MD_CTX_new()) {
    if (context_ == nullptr || EVP_DigestInit_ex(context_, EVP_sha256(), nullptr) != 1) fail();
  }
  ~Sha256() { EVP_MD_CTX_free(context_); }
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(const char* data, std::size_t bytes) {
    if (EVP_DigestUpdate(context_, data, bytes) != 1) fail();
  }
  std::array<unsigned char, kDigestBytes> finish() {
    std::array<unsigned char, kDigestBytes> digest{};
    unsigned int length = 0;
    if (EVP_DigestFinal_ex(context_, digest.data(), &length) != 1 || length != kDigestBytes) fail();
    return digest;
  }

 private:
  [[noreturn]] static void fail() { throw std::runtime_error("SHA-256 computation failed (OpenSSL)"); }
  EVP_MD_CTX* context_;
};

std::array<unsigned char, kDigestBytes> sha256(const char* data, std::size_t bytes) {
  Sha256 digest;
  digest.update(data, bytes);
  return digest.finish();
}

// Section table entry and where its raw bytes are (in the bundle being saved).
struct Section {
  std::string name, dtype;
  std::int64_t rows = 0, cols = 0;
  const char* data = nullptr;
  std::size_t bytes = 0;
};

template <typename Scalar>
Section section(const std::string& name, const std::string& dtype, const Scalar* data, std::int64_t rows,
                std::int64_t cols) {
  return {name, dtype, rows, cols, reinterpret_cast<const char*>(data),
          static_cast<std::size_t>(rows * cols) * sizeof(Scalar)};
}

Section index_section(const std::string& name, const std::vector<int>& v) {
  return section(name, "i32", v.data(), static_cast<std::int64_t>(v.size()), 1);
}

void write_all(int fd, const char* data, std::size_t bytes, const std::string& path) {
  while (bytes > 0) {
    const ssize_t n = ::write(fd, data, bytes);
    if (n < 0) throw std::runtime_error("cannot write model bundle '" + path + "': " + std::strerror(errno));
    data += n;
    bytes -= static_cast<std::size_t>(n);
  }
}

// Reads sections back with their declared dtype and shape checked.
class SectionReader {
 public:
  SectionReader(const nlohmann::json& table, const char* area, std::size_t area_bytes, std::string path)
      : area_(area), area_bytes_(area_bytes), path_(std::move(path)) {
    for (const auto& entry : table) entries_[entry.at("name").get<std::string>()] = entry;
  }
  template <typename Scalar>
  const Scalar* get(const std::string& name, const std::string& dtype, std::int64_t* rows, std::int64_t cols) const {
    const auto it = entries_.find(name);
    if (it == entries_.end()) fail("has no section '" + name + "'");
    const auto& e = it->second;
    const std::int64_t r = e.at("rows").get<std::int64_t>(), c = e.at("cols").get<std::int64_t>();
    const std::uint64_t offset = e.at("offset").get<std::uint64_t>(), bytes = e.at("bytes").get<std::uint64_t>();
    if (e.at("dtype").get<std::string>() != dtype || c != cols || r < 0 ||
        bytes != static_cast<std::uint64_t>(r * c) * sizeof(Scalar)) {
      fail("section '" + name + "' has an unexpected type or shape");
    }
    if (offset + bytes > area_bytes_) fail("section '" + name + "' lies outside the file");
    *rows = r;
    return reinterpret_cast<const Scalar*>(area_ + offset);
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("model bundle '" + path_ + "' " + what);
  }

 private:
  const char* area_;
  std::size_t area_bytes_;
  std::string path_;
  std::map<std::string, nlohmann::json> entries_;
};

template <typename Matrix, typename Scalar>
Matrix matrix_from(const Scalar* data, std::int64_t rows, std::int64_t cols) {
  Matrix m(rows, cols);
  std::memcpy(m.data(), data, static_cast<std::size_t>(rows * cols) * sizeof(Scalar));
  return m;
}

std::vector<int> vector_from(const int* data, std::int64_t n) { return std::vector<int>(data, data + n); }

}  // namespace

std::string file_sha256(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open '" + path + "' to checksum it");
  Sha256 digest;
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    digest.update(buffer.data(), static_cast<std::size_t>(in.gcount()));
  }
  const auto d = digest.finish();
  return to_hex(d.data(), d.size());
}

std::string save_model_bundle(const std::string& path, const ModelBundle& bundle) {
  const BrainModel& m = bundle.model;
  std::vector<std::uint8_t> labels;
  for (TissueLabel l : m.mesh.labels) labels.push_back(static_cast<std::uint8_t>(l));
  const Eigen::MatrixXf& c = bundle.compliance.matrix();  // column-major; symmetric, so rows = columns
  std::vector<Section> sections = {
      section("mesh.nodes_mm", "f64", m.mesh.rest_positions_mm.data(), m.mesh.rest_positions_mm.rows(), 3),
      section("mesh.tets", "i32", m.mesh.tets.data(), m.mesh.tets.rows(), 4),
      section("mesh.labels", "u8", labels.data(), static_cast<std::int64_t>(labels.size()), 1),
      section("surface.vertices_mm", "f64", m.surface.vertices_mm.data(), m.surface.vertices_mm.rows(), 3),
      section("surface.triangles", "i32", m.surface.triangles.data(), m.surface.triangles.rows(), 3),
      section("vessels.points_mm", "f64", m.vessels.points_mm.data(), m.vessels.points_mm.rows(), 3),
      section("vessels.edges", "i32", m.vessels.edges.data(), m.vessels.edges.rows(), 2),
      section("vessels.radii_mm", "f64", bundle.vessel_radii_mm.data(),
              static_cast<std::int64_t>(bundle.vessel_radii_mm.size()), 1),
      index_section("bc.omega_vertices", m.omega_vertices),
      index_section("bc.psi_vertices", m.psi_vertices),
      index_section("bc.fixed_nodes", m.fixed_nodes),
      section("compliance_mm_per_n", "f32", c.data(), c.rows(), c.cols()),
      section("mri.voxels", "f32", bundle.mri.voxels.data(), static_cast<std::int64_t>(bundle.mri.voxels.size()), 1),
      section("labels.voxels", "u16", bundle.labels.voxels.data(), static_cast<std::int64_t>(bundle.labels.voxels.size()), 1),
  };
  nlohmann::json table = nlohmann::json::array();
  std::uint64_t offset = 0;
  for (const Section& s : sections) {
    table.push_back({{"name", s.name}, {"dtype", s.dtype}, {"rows", s.rows}, {"cols", s.cols},
                     {"offset", offset}, {"bytes", s.bytes}});
    offset += s.bytes;
  }
  nlohmann::json header = {
      {"format", "brainshift-model"},
      {"format_version", ModelBundle::kFormatVersion},
      {"software_version", software_version()},
      {"case_id", bundle.case_id},
      {"parameters_yaml", to_yaml(bundle.parameters)},
      {"mri_geometry", {{"size", bundle.mri.size}, {"X_ras_ijk", bundle.mri.X_ras_ijk}, {"frame", "RAS"}, {"units", "mm"}}},
      {"input_sha256", bundle.input_sha256},
      {"counts", {{"nodes", m.mesh.node_count()}, {"tets", m.mesh.tet_count()},
                  {"surface_vertices", m.surface.vertices_mm.rows()}, {"vessel_points", m.vessels.points_mm.rows()},
                  {"omega", m.omega_vertices.size()}, {"psi", m.psi_vertices.size()}, {"fixed", m.fixed_nodes.size()}}},
      {"sections", table},
  };
  const std::string header_text = header.dump(1);

  std::string preamble(kMagic, 16);
  const std::uint32_t version = ModelBundle::kFormatVersion, reserved = 0;
  const std::uint64_t header_bytes = header_text.size();
  preamble.append(reinterpret_cast<const char*>(&version), 4);
  preamble.append(reinterpret_cast<const char*>(&reserved), 4);
  preamble.append(reinterpret_cast<const char*>(&header_bytes), 8);
  preamble += header_text;
  // The file: preamble and header, the sections in table order, the SHA-256 of all that.
  // Written from where the bundle holds its data, with no copy of the whole.
  Sha256 digesting;
  const auto write_digested = [&](int fd, const char* data, std::size_t bytes, const std::string& file) {
    digesting.update(data, bytes);
    write_all(fd, data, bytes, file);
  };

  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path temporary = target.string() + ".partial-" + std::to_string(::getpid());
  std::array<unsigned char, kDigestBytes> digest{};
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create model bundle '" + temporary.string() + "': " + std::strerror(errno));
  try {
    write_digested(fd, preamble.data(), preamble.size(), temporary.string());
    for (const Section& s : sections) write_digested(fd, s.data, s.bytes, temporary.string());
    digest = digesting.finish();
    write_all(fd, reinterpret_cast<const char*>(digest.data()), digest.size(), temporary.string());
    if (::fsync(fd) != 0) throw std::runtime_error("cannot sync model bundle '" + temporary.string() + "'");
  } catch (...) {
    ::close(fd);
    fs::remove(temporary);
    throw;
  }
  ::close(fd);
  std::error_code error;
  fs::rename(temporary, target, error);
  if (error) {
    fs::remove(temporary);
    throw std::runtime_error("cannot rename model bundle into '" + path + "': " + error.message());
  }
  const fs::path directory = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const int dir_fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
  return to_hex(digest.data(), digest.size());
}

ModelBundle load_model_bundle(const std::string& path, std::string* sha256_hex) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error("cannot open model bundle '" + path + "'");
  const std::streamoff file_bytes = in.tellg();
  in.seekg(0);
  const auto fail = [&](const std::string& what) { throw std::runtime_error("model bundle '" + path + "' " + what); };
  if (file_bytes < static_cast<std::streamoff>(kPreambleBytes)) fail("is too short to be a model bundle (truncated or another file)");
  std::string bytes(static_cast<std::size_t>(file_bytes), '\0');
  in.read(bytes.data(), file_bytes);
  if (in.gcount() != file_bytes) fail("could not be read completely");
  if (std::memcmp(bytes.data(), kMagic, 16) != 0) fail("is not a brainshift model bundle (bad magic)");
  std::uint32_t version = 0;
  std::uint64_t header_bytes = 0;
  std::memcpy(&version, bytes.data() + 16, 4);
  std::memcpy(&header_bytes, bytes.data() + 24, 8);
  if (version != ModelBundle::kFormatVersion) {
    fail("has format version " + std::to_string(version) + "; this build reads version " +
         std::to_string(ModelBundle::kFormatVersion) + " (rebuild the model)");
  }
  if (header_bytes > bytes.size() - kPreambleBytes) fail("is truncated (header cut off)");
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(bytes.substr(kPreambleBytes, header_bytes));
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("has an unreadable header: ") + e.what());
  }
  std::uint64_t section_bytes = 0;
  for (const auto& s : header.at("sections")) section_bytes += s.at("bytes").get<std::uint64_t>();
  const std::uint64_t expected = kPreambleBytes + header_bytes + section_bytes + kDigestBytes;
  if (static_cast<std::uint64_t>(file_bytes) < expected) {
    fail("is truncated: " + std::to_string(file_bytes) + " bytes, expected " + std::to_string(expected));
  }
  if (static_cast<std::uint64_t>(file_bytes) > expected) fail("has trailing bytes after its checksum");
  const std::size_t body = bytes.size() - kDigestBytes;
  const auto digest = sha256(bytes.data(), body);
  if (std::memcmp(digest.data(), bytes.data() + body, kDigestBytes) != 0) {
    fail("fails its SHA-256 checksum: the file is damaged and is not used");
  }
  if (sha256_hex) *sha256_hex = to_hex(digest.data(), digest.size());

  ModelBundle b;
  try {
    b.case_id = header.at("case_id").get<std::string>();
    b.software_version = header.at("software_version").get<std::string>();
    const auto mri_size = header.at("mri_geometry").at("size").get<std::array<std::int64_t, 3>>();
    const auto X_ras_ijk_mri = header.at("mri_geometry").at("X_ras_ijk").get<std::array<double, 16>>();
    b.input_sha256 = header.at("input_sha256").get<std::map<std::string, std::string>>();
    b.parameters = parse_parameters_yaml(header.at("parameters_yaml").get<std::string>(), "model bundle '" + path + "'");
    const SectionReader r(header.at("sections"), bytes.data() + kPreambleBytes + header_bytes, section_bytes, path);
    std::int64_t n = 0;
    using RowMajor3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
    BrainModel& m = b.model;
    const double* nodes = r.get<double>("mesh.nodes_mm", "f64", &n, 3);
    m.mesh.rest_positions_mm = matrix_from<RowMajor3d>(nodes, n, 3);
    const int* tets = r.get<int>("mesh.tets", "i32", &n, 4);
    m.mesh.tets = matrix_from<Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>>(tets, n, 4);
    const std::uint8_t* labels = r.get<std::uint8_t>("mesh.labels", "u8", &n, 1);
    if (n != m.mesh.tet_count()) r.fail("has " + std::to_string(n) + " tet labels for " + std::to_string(m.mesh.tet_count()) + " tets");
    for (std::int64_t t = 0; t < n; ++t) {
      if (labels[t] > static_cast<std::uint8_t>(TissueLabel::kTumor)) r.fail("has an unknown tissue label");
      m.mesh.labels.push_back(static_cast<TissueLabel>(labels[t]));
    }
    apply_material_parameters(m.mesh, b.parameters.material);
    const double* sv = r.get<double>("surface.vertices_mm", "f64", &n, 3);
    m.surface.vertices_mm = matrix_from<RowMajor3d>(sv, n, 3);
    const int* st = r.get<int>("surface.triangles", "i32", &n, 3);
    m.surface.triangles = matrix_from<Triangles>(st, n, 3);
    const double* vp = r.get<double>("vessels.points_mm", "f64", &n, 3);
    m.vessels.points_mm = matrix_from<RowMajor3d>(vp, n, 3);
    const int* ve = r.get<int>("vessels.edges", "i32", &n, 2);
    m.vessels.edges = matrix_from<Edges>(ve, n, 2);
    const double* radii = r.get<double>("vessels.radii_mm", "f64", &n, 1);
    b.vessel_radii_mm.assign(radii, radii + n);
    const int* omega = r.get<int>("bc.omega_vertices", "i32", &n, 1);
    m.omega_vertices = vector_from(omega, n);
    const int* psi = r.get<int>("bc.psi_vertices", "i32", &n, 1);
    m.psi_vertices = vector_from(psi, n);
    const int* fixed = r.get<int>("bc.fixed_nodes", "i32", &n, 1);
    m.fixed_nodes = vector_from(fixed, n);
    std::int64_t rows = 0;
    const auto& table = header.at("sections");
    std::int64_t cols = 0;
    for (const auto& s : table)
      if (s.at("name") == "compliance_mm_per_n") cols = s.at("cols").get<std::int64_t>();
    const float* c = r.get<float>("compliance_mm_per_n", "f32", &rows, cols);
    if (rows != cols) r.fail("has a non-square compliance block");
    b.compliance = Compliance(matrix_from<Eigen::MatrixXf>(c, rows, cols));
    const std::int64_t voxels = mri_size[0] * mri_size[1] * mri_size[2];
    const float* mri = r.get<float>("mri.voxels", "f32", &n, 1);
    if (n != voxels) r.fail("has " + std::to_string(n) + " MRI voxels for a grid of " + std::to_string(voxels));
    b.mri = make_volume<float>(mri_size, X_ras_ijk_mri, 0.0f);
    std::memcpy(b.mri.voxels.data(), mri, static_cast<std::size_t>(n) * sizeof(float));
    const std::uint16_t* labels_voxels = r.get<std::uint16_t>("labels.voxels", "u16", &n, 1);
    if (n != voxels) r.fail("has " + std::to_string(n) + " label voxels for a grid of " + std::to_string(voxels));
    b.labels = make_volume<std::uint16_t>(mri_size, X_ras_ijk_mri, 0);
    std::memcpy(b.labels.voxels.data(), labels_voxels, static_cast<std::size_t>(n) * sizeof(std::uint16_t));
    m.validate();
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("has an inconsistent header: ") + e.what());
  } catch (const std::invalid_argument& e) {
    fail(std::string("holds an invalid model: ") + e.what());
  }
  return b;
}

}  // namespace brainshift
