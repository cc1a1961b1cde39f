#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "protocol/recording_writer.h"
#include "protocol/string_codec.h"

using namespace brainshift::protocol;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST_CASE("brainshift_recording lists and exports the intact records of a torn recording", "[recording]") {
  const fs::path dir = fs::temp_directory_path() / ("brainshift_tool_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path rec = dir / "session.igtlrec";
  const WireMessage a = encode_string(Text{3, "first"}, Envelope{HeaderVersion::kV1, "Nav", 0, 0, {}});
  const WireMessage b = encode_string(Text{3, "second"}, Envelope{HeaderVersion::kV2, "Srv", 0, 4, {}});
  {
    RecordingWriter w(rec);
    w.append(Direction::kReceived, 10, a);
    w.append(Direction::kSent, 20, b);
    w.append(Direction::kReceived, 30, a);
  }
  fs::resize_file(rec, fs::file_size(rec) - 5);  // tear the third record
  const std::string tool = BRAINSHIFT_RECORDING_TOOL;
  REQUIRE(std::system(("\"" + tool + "\" list \"" + rec.string() + "\" > \"" + (dir / "list.txt").string() +
                       "\" 2> \"" + (dir / "err.txt").string() + "\"").c_str()) == 0);
  const std::string list = slurp(dir / "list.txt");
  CAPTURE(list);
  CHECK(std::count(list.begin(), list.end(), '\n') == 2);
  CHECK_THAT(list, Catch::Contains("in\t10\tv1\tSTRING\tNav") && Catch::Contains("out\t20\tv2\tSTRING\tSrv"));
  CHECK_THAT(slurp(dir / "err.txt"), Catch::Contains("torn tail"));

  REQUIRE(std::system(("\"" + tool + "\" export \"" + rec.string() + "\" \"" + (dir / "out").string() +
                       "\" > /dev/null 2>&1").c_str()) == 0);
  const auto wire_b = b.flatten();
  CHECK(slurp(dir / "out" / "000001_out_STRING_Srv.igtl") ==
        std::string(reinterpret_cast<const char*>(wire_b.data()), wire_b.size()));
  CHECK(std::distance(fs::directory_iterator(dir / "out"), fs::directory_iterator{}) == 2);

  CHECK(std::system(("\"" + tool + "\" list \"" + (dir / "list.txt").string() + "\" > /dev/null 2>&1").c_str()) != 0);
  fs::remove_all(dir);
}
