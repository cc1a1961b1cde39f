// The case store: atomic replacement, restart survival, leftovers of a crash, ids that
// cannot leave the store.
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>

#include "protocol/image_codec.h"
#include "protocol/frame_reader.h"
#include "server/atomic_file.h"
#include "server/case_store.h"
#include "tests/server/test_support.h"

using namespace brainshift;
using namespace brainshift::server;
using namespace brainshift::server::testing;
namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

std::span<const std::byte> bytes(const std::string& s) { return std::as_bytes(std::span<const char>(s.data(), s.size())); }

protocol::Frame frame_of_image(const protocol::ImageVolume& image, const std::string& device) {
  const auto wire = protocol::encode_image(image, protocol::Envelope{protocol::HeaderVersion::kV1, device, 7, 0, {}});
  const auto flat = wire.flatten();
  protocol::FrameReader reader;
  reader.feed(flat);
  return *reader.take_frame();
}

}  // namespace

TEST_CASE("write_file_atomically replaces the whole content and leaves no temporary", "[store]") {
  TempDir dir("atomic");
  const fs::path target = dir.path() / "model.bundle";
  write_file_atomically(target, {bytes("old content")});
  write_file_atomically(target, {bytes("new "), bytes("content")});
  CHECK(read_text(target) == "new content");
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    ++files;
    CHECK_FALSE(is_temporary_name(e.path().filename().string()));
  }
  CHECK(files == 1);
}

TEST_CASE("temporary names are recognised and sit beside their target", "[store]") {
  const fs::path tmp = temporary_path_for("/a/b/model.bundle");
  CHECK(tmp.parent_path() == "/a/b");
  CHECK(is_temporary_name(tmp.filename().string()));
  CHECK_FALSE(is_temporary_name("model.bundle"));
  CHECK_FALSE(is_temporary_name("MRI.igtl"));
  CHECK(temporary_path_for("/a/b/model.bundle") != tmp);
}

TEST_CASE("a committed bundle survives a restart and a second commit replaces it", "[store]") {
  TempDir dir("store");
  {
    CaseStore store(dir.path());
    const fs::path t1 = store.new_bundle_path("case_A");
    write_text(t1, "bundle one");
    store.commit_bundle("case_A", t1);
    CHECK(store.has_model("case_A"));
  }
  CaseStore reopened(dir.path());
  REQUIRE(reopened.has_model("case_A"));
  CHECK(read_text(reopened.model_path("case_A")) == "bundle one");
  const fs::path t2 = reopened.new_bundle_path("case_A");
  write_text(t2, "bundle two");
  reopened.commit_bundle("case_A", t2);
  CHECK(read_text(reopened.model_path("case_A")) == "bundle two");
  CHECK_FALSE(fs::exists(t2));
  const auto list = reopened.list();
  REQUIRE(list.size() == 1);
  CHECK(list[0].id == "case_A");
  CHECK(list[0].model_bytes == std::string("bundle two").size());
}

TEST_CASE("an empty or missing bundle is refused and the previous model stays", "[store]") {
  TempDir dir("store");
  CaseStore store(dir.path());
  const fs::path t1 = store.new_bundle_path("c1");
  write_text(t1, "good");
  store.commit_bundle("c1", t1);
  const fs::path t2 = store.new_bundle_path("c1");
  write_text(t2, "");
  CHECK_THROWS_WITH(store.commit_bundle("c1", t2), Catch::Contains("no model bundle"));
  CHECK_THROWS_WITH(store.commit_bundle("c1", store.new_bundle_path("c1")), Catch::Contains("no model bundle"));
  CHECK(read_text(store.model_path("c1")) == "good");
}

TEST_CASE("temporary leftovers of an interrupted write are removed at start, models kept", "[store]") {
  TempDir dir("store");
  fs::path leftover;
  {
    CaseStore store(dir.path());
    const fs::path t = store.new_bundle_path("c1");
    write_text(t, "model");
    store.commit_bundle("c1", t);
    leftover = store.new_bundle_path("c1");
    write_text(leftover, "half a bund");  // a build killed mid-write
  }
  CaseStore reopened(dir.path());
  CHECK(reopened.temporaries_removed_at_start() == 1);
  CHECK_FALSE(fs::exists(leftover));
  CHECK(read_text(reopened.model_path("c1")) == "model");
}

TEST_CASE("preop messages are stored exactly and read back as frames", "[store]") {
  TempDir dir("store");
  CaseStore store(dir.path());
  const protocol::Frame f = frame_of_image(test_volume(4, {1, 2, 3}), "MRI");
  store.save_preop("c1", "MRI", f);
  const auto back = store.load_preop("c1", "MRI");
  REQUIRE(back);
  CHECK(back->raw_header == f.raw_header);
  CHECK(back->body == f.body);
  CHECK_FALSE(store.load_preop("c1", "LABELS"));
  const auto summary = store.find("c1");
  REQUIRE(summary);
  CHECK(summary->preop == std::vector<std::string>{"MRI"});
  CHECK_FALSE(summary->has_model);
}

TEST_CASE("case parameters persist across a restart", "[store]") {
  TempDir dir("store");
  Parameters p;
  p.constraints.outlier_threshold_mm = 2.25;
  CaseStore(dir.path()).save_parameters("c1", p);
  const auto back = CaseStore(dir.path()).load_parameters("c1");
  REQUIRE(back);
  CHECK(back->constraints.outlier_threshold_mm == 2.25);
}

TEST_CASE("a case id with path characters never reaches the file system", "[store]") {
  TempDir dir("store");
  CaseStore store(dir.path());
  for (const char* bad : {"../escape", "a/b", "..", "/tmp/x"}) {
    CAPTURE(bad);
    CHECK_THROWS_AS(store.new_bundle_path(bad), std::invalid_argument);
    CHECK_THROWS_AS(store.model_path(bad), std::invalid_argument);
    CHECK_FALSE(store.has_model(bad));
    CHECK_FALSE(store.find(bad));
  }
  CHECK_FALSE(fs::exists(dir.path() / "escape"));
  CHECK(store.list().empty());
}
