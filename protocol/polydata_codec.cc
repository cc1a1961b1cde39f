#include "protocol/polydata_codec.h"

#include <cmath>

#include "protocol/byte_order.h"
#include "protocol/error.h"

namespace brainshift::protocol {
namespace {

constexpr std::uint8_t kPointScalars = 0x00;
constexpr std::size_t kMaxAttributeName = 255;

// Reads `count` cells occupying `size_bytes`; calls visit(indices) for each.
template <typename Visit>
void read_cells(ByteReader& r, std::uint32_t count, std::uint32_t size_bytes, std::uint32_t npoints,
                const char* what, Visit visit) {
  if (size_bytes % 4 != 0) {
    throw ProtocolError(r.what() + ": SIZE of " + what + " is " + std::to_string(size_bytes) +
                        " bytes, not a multiple of 4");
  }
  ByteReader cells(r.take(size_bytes, what), r.what() + " " + what);
  std::vector<std::uint32_t> idx;
  for (std::uint32_t c = 0; c < count; ++c) {
    const std::uint32_t n = cells.u32("cell size");
    if (std::uint64_t{n} * 4 > cells.remaining()) {
      throw ProtocolError(cells.what() + ": cell " + std::to_string(c) + " claims " +
                          std::to_string(n) + " points but only " +
                          std::to_string(cells.remaining() / 4) + " indices remain");
    }
    idx.resize(n);
    for (auto& i : idx) {
      i = cells.u32("point index");
      if (i >= npoints) {
        throw ProtocolError(cells.what() + ": cell " + std::to_string(c) + " uses point " +
                            std::to_string(i) + " of " + std::to_string(npoints));
      }
    }
    visit(c, idx);
  }
  if (cells.remaining() != 0) {
    throw ProtocolError(cells.what() + ": " + std::to_string(cells.remaining()) +
                        " bytes left after " + std::to_string(count) + " cells");
  }
}

}  // namespace

WireMessage encode_polydata(const PolyMesh& m, const Envelope& envelope) {
  const std::string what = "POLYDATA '" + envelope.device_name + "'";
  const std::uint64_t npoints = m.p_ras.size();
  if (npoints > 0xffffffffu / 12) throw ProtocolError(what + ": " + std::to_string(npoints) + " points, too many");
  auto check_index = [&](std::uint32_t i, const char* cell) {
    if (i >= npoints) {
      throw ProtocolError(what + ": " + cell + " uses point " + std::to_string(i) + " of " +
                          std::to_string(npoints));
    }
  };
  std::uint64_t line_words = 0;
  for (const auto& l : m.lines) {
    for (auto i : l) check_index(i, "a line");
    line_words += 1 + l.size();
  }
  for (const auto& t : m.triangles)
    for (auto i : t) check_index(i, "a triangle");
  const bool scalars = !m.point_scalars.empty();
  if (scalars && m.point_scalars.size() != npoints) {
    throw ProtocolError(what + ": " + std::to_string(m.point_scalars.size()) + " point scalars for " +
                        std::to_string(npoints) + " points");
  }
  if (scalars && (m.scalars_name.empty() || m.scalars_name.size() > kMaxAttributeName ||
                  m.scalars_name.find('\0') != std::string::npos)) {
    throw ProtocolError(what + ": scalars name '" + m.scalars_name + "' must have 1..255 bytes, no NUL");
  }
  const std::uint64_t tri_words = 4 * std::uint64_t{m.triangles.size()};
  if (line_words * 4 > 0xffffffffu || tri_words * 4 > 0xffffffffu) {
    throw ProtocolError(what + ": cell arrays exceed 4 GiB");
  }
  std::vector<std::byte> c;
  c.reserve(static_cast<std::size_t>(40 + 12 * npoints + 4 * (line_words + tri_words) +
                                     (scalars ? 6 + m.scalars_name.size() + 2 + 4 * npoints : 0)));
  ByteWriter w(c);
  w.u32(static_cast<std::uint32_t>(npoints));
  w.u32(0);
  w.u32(0);
  w.u32(static_cast<std::uint32_t>(m.lines.size()));
  w.u32(static_cast<std::uint32_t>(line_words * 4));
  w.u32(static_cast<std::uint32_t>(m.triangles.size()));
  w.u32(static_cast<std::uint32_t>(tri_words * 4));
  w.u32(0);
  w.u32(0);
  w.u32(scalars ? 1 : 0);
  for (const auto& p : m.p_ras)
    for (double x : p) w.f32(static_cast<float>(x));
  for (const auto& l : m.lines) {
    w.u32(static_cast<std::uint32_t>(l.size()));
    for (auto i : l) w.u32(i);
  }
  for (const auto& t : m.triangles) {
    w.u32(3);
    for (auto i : t) w.u32(i);
  }
  if (scalars) {
    w.u8(kPointScalars);
    w.u8(1);
    w.u32(static_cast<std::uint32_t>(npoints));
    w.text(m.scalars_name);
    w.u8(0);
    if ((m.scalars_name.size() + 1) % 2 == 1) w.u8(0);
    for (float s : m.point_scalars) w.f32(s);
  }
  return encode_message("POLYDATA", envelope, c);
}

PolyMesh decode_polydata(const Frame& frame) {
  ByteReader r(frame.content(), "POLYDATA '" + frame.header.device_name + "'");
  const std::uint32_t npoints = r.u32("NPOINTS");
  const std::uint32_t nvertices = r.u32("NVERTICES");
  const std::uint32_t size_vertices = r.u32("SIZE_VERTICES");
  const std::uint32_t nlines = r.u32("NLINES");
  const std::uint32_t size_lines = r.u32("SIZE_LINES");
  const std::uint32_t npolygons = r.u32("NPOLYGONS");
  const std::uint32_t size_polygons = r.u32("SIZE_POLYGONS");
  const std::uint32_t nstrips = r.u32("NTRIANGLE_STRIPS");
  const std::uint32_t size_strips = r.u32("SIZE_TRIANGLE_STRIPS");
  const std::uint32_t nattributes = r.u32("NATTRIBUTES");
  if (nvertices != 0 || size_vertices != 0) {
    throw ProtocolError(r.what() + ": " + std::to_string(nvertices) +
                        " VERTICES cells; vertex cells are not supported");
  }
  if (std::uint64_t{npoints} * 12 > r.remaining()) {
    throw ProtocolError(r.what() + ": " + std::to_string(npoints) + " points need " +
                        std::to_string(std::uint64_t{npoints} * 12) + " bytes, " +
                        std::to_string(r.remaining()) + " remain");
  }
  PolyMesh m;
  m.p_ras.resize(npoints);
  for (auto& p : m.p_ras) {
    for (auto& x : p) {
      x = r.f32("point");
      if (!std::isfinite(x)) throw ProtocolError(r.what() + ": a point coordinate is not finite");
    }
  }
  read_cells(r, nlines, size_lines, npoints, "LINES", [&](std::uint32_t, const auto& idx) {
    m.lines.emplace_back(idx.begin(), idx.end());
  });
  read_cells(r, npolygons, size_polygons, npoints, "POLYGONS", [&](std::uint32_t c, const auto& idx) {
    if (idx.size() < 3) {
      throw ProtocolError(r.what() + ": polygon " + std::to_string(c) + " has " +
                          std::to_string(idx.size()) + " points, fewer than 3");
    }
    for (std::size_t k = 1; k + 1 < idx.size(); ++k) m.triangles.push_back({idx[0], idx[k], idx[k + 1]});
  });
  read_cells(r, nstrips, size_strips, npoints, "TRIANGLE_STRIPS", [&](std::uint32_t c, const auto& idx) {
    if (idx.size() < 3) {
      throw ProtocolError(r.what() + ": triangle strip " + std::to_string(c) + " has " +
                          std::to_string(idx.size()) + " points, fewer than 3");
    }
    for (std::size_t k = 0; k + 2 < idx.size(); ++k) {
      if (k % 2 == 0) m.triangles.push_back({idx[k], idx[k + 1], idx[k + 2]});
      else m.triangles.push_back({idx[k + 1], idx[k], idx[k + 2]});
    }
  });
  struct Attr { std::uint8_t type, components; std::uint32_t n; std::string name; };
  if (std::uint64_t{nattributes} * 6 > r.remaining()) {
    throw ProtocolError(r.what() + ": " + std::to_string(nattributes) + " attribute headers need " +
                        std::to_string(std::uint64_t{nattributes} * 6) + " bytes, " +
                        std::to_string(r.remaining()) + " remain");
  }
  std::vector<Attr> attrs(nattributes);
  for (auto& a : attrs) {
    a.type = r.u8("attribute type");
    a.components = r.u8("attribute components");
    a.n = r.u32("attribute count");
  }
  std::uint64_t name_bytes = 0;
  for (auto& a : attrs) {
    std::string name;
    for (;;) {
      const auto c = static_cast<char>(r.u8("attribute name"));
      if (c == '\0') break;
      if (name.size() == kMaxAttributeName) throw ProtocolError(r.what() + ": attribute name longer than 255");
      name += c;
    }
    name_bytes += name.size() + 1;
    a.name = std::move(name);
  }
  if (name_bytes % 2 == 1) r.u8("name padding");
  for (const auto& a : attrs) {
    const std::uint64_t bytes = std::uint64_t{a.n} * a.components * 4;
    if (bytes > r.remaining()) {
      throw ProtocolError(r.what() + ": attribute '" + a.name + "' needs " + std::to_string(bytes) +
                          " bytes, " + std::to_string(r.remaining()) + " remain");
    }
    const bool keep = m.point_scalars.empty() && a.type == kPointScalars && a.components == 1 &&
                      a.n == npoints && npoints > 0;
    if (!keep) {
      r.take(static_cast<std::size_t>(bytes), "attribute data");
      continue;
    }
    m.scalars_name = a.name;
    m.point_scalars.resize(a.n);
    for (auto& s : m.point_scalars) s = r.f32("attribute data");
  }
  if (r.remaining() != 0) {
    throw ProtocolError(r.what() + ": " + std::to_string(r.remaining()) + " bytes after the last attribute");
  }
  return m;
}

}  // namespace brainshift::protocol
