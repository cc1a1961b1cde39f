// Reading 3D Slicer markups (.mrk.json, .fcsv) into RAS mm, and pairing by label.
#include "intraop/markups_io.h"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace brainshift;
namespace fs = std::filesystem;

namespace {

// A scratch directory for the files of one test, removed afterwards.
struct ScratchDir {
  fs::path path = fs::temp_directory_path() / ("brainshift_markups_test_" + std::to_string(::getpid()));
  ScratchDir() { fs::create_directories(path); }
  ~ScratchDir() { fs::remove_all(path); }
  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = path / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
};

// The same three points, written by Slicer in LPS (x, y negated) and in RAS.
Positions ras_points() {
  Positions p(3, 3);
  p << 12.5, -30.25, 41.0,  //
      -7.0, 55.5, -3.125,   //
      0.0, 0.5, 60.0;
  return p;
}

const char* kJsonLps =
    R"({"@schema": "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/Resources/Schema/markups-schema-v1.0.3.json#",
"markups": [{"type": "Fiducial", "coordinateSystem": "LPS", "coordinateUnits": "mm", "controlPoints": [
  {"id": "1", "label": "V1", "position": [-12.5, 30.25, 41.0], "positionStatus": "defined"},
  {"id": "2", "label": "V2", "position": [7.0, -55.5, -3.125]},
  {"id": "3", "label": "unplaced", "positionStatus": "undefined"},
  {"id": "4", "label": "V3", "position": [-0.0, -0.5, 60.0], "orientation": [1,0,0,0,1,0,0,0,1]}
], "display": {"visibility": true}}]})";

const char* kJsonRas = R"({"markups": [
  {"type": "Fiducial", "coordinateSystem": "RAS", "controlPoints": [{"label": "V1", "position": [12.5, -30.25, 41.0]}]},
  {"type": "Fiducial", "coordinateSystem": "RAS", "coordinateUnits": "um", "controlPoints": [
    {"label": "V2", "position": [-7000.0, 55500.0, -3125.0]},
    {"label": "V3", "position": [0.0, 500.0, 60000.0]}]}]})";

// Slicer 4.11 / 5.x writes this header; LPS.
const char* kFcsvLps =
    "# Markups fiducial file version = 4.11\n"
    "# CoordinateSystem = LPS\n"
    "# columns = id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,desc,associatedNodeID\n"
    "1,-12.5,30.25,41,0,0,0,1,1,1,0,V1,,vtkMRMLScalarVolumeNode1\n"
    "2,7,-55.5,-3.125,0,0,0,1,1,1,0,V2,near the tumor,\n"
    "3,-0,-0.5,60,0,0,0,1,1,1,0,V3,,\r\n";

// Older Slicer: numeric coordinate system (0 = RAS), no columns line, a quoted label.
const char* kFcsvRasNumeric =
    "# Markups fiducial file version = 4.6\n"
    "# CoordinateSystem = 0\n"
    "vtkMRMLMarkupsFiducialNode_0,12.5,-30.25,41,0,0,0,1,1,1,0,V1,,\n"
    "vtkMRMLMarkupsFiducialNode_1, -7 , 55.5 ,-3.125,0,0,0,1,1,1,0,V2,,\n"
    "\n"
    "vtkMRMLMarkupsFiducialNode_2,0,0.5,60,0,0,0,1,1,1,0,\"V3, \"\"deep\"\"\",,\n";

void check_points(const MarkupsPointList& list) {
  REQUIRE(list.points_ras_mm.rows() == 3);
  CHECK((list.points_ras_mm - ras_points()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(list.labels[0] == "V1");
  CHECK(list.labels[1] == "V2");
}

}  // namespace

TEST_CASE("markups json in LPS and in RAS (mm and um) read as the same RAS points", "[markups]") {
  const ScratchDir dir;
  const MarkupsPointList lps = read_markups(dir.write("landmarks.mrk.json", kJsonLps));
  check_points(lps);
  CHECK(lps.labels[2] == "V3");
  CHECK(lps.skipped_unplaced == 1);
  const MarkupsPointList ras = read_markups(dir.write("landmarks_ras.json", kJsonRas));
  check_points(ras);
  CHECK(ras.skipped_unplaced == 0);
  // No coordinateSystem: the schema's default, LPS.
  const MarkupsPointList implicit =
      parse_markups_json(R"({"markups":[{"controlPoints":[{"label":"a","position":[1,2,3]}]}]})", "inline");
  CHECK(implicit.points_ras_mm.row(0) == Eigen::RowVector3d(-1, -2, 3));
}

TEST_CASE("fcsv in LPS (named columns) and RAS (numeric, legacy layout) read as the same RAS points", "[markups]") {
  const ScratchDir dir;
  const MarkupsPointList lps = read_markups(dir.write("landmarks.fcsv", kFcsvLps));
  check_points(lps);
  CHECK(lps.labels[2] == "V3");
  const MarkupsPointList ras = read_markups(dir.write("old.fcsv", kFcsvRasNumeric));
  check_points(ras);
  CHECK(ras.labels[2] == "V3, \"deep\"");
  // Columns in another order are followed by name.
  const MarkupsPointList reordered =
      parse_markups_fcsv("# CoordinateSystem = 1\n# columns = label,z,y,x\nP,3,2,1\n", "reordered");
  CHECK(reordered.labels[0] == "P");
  CHECK(reordered.points_ras_mm.row(0) == Eigen::RowVector3d(-1, -2, 3));
}

TEST_CASE("malformed markups name the file and the line or field", "[markups]") {
  const ScratchDir dir;
  CHECK_THROWS_WITH(read_markups(dir.write("broken.mrk.json", "{\"markups\": [")),
                    Catch::Contains("broken.mrk.json") && Catch::Contains("not valid JSON"));
  CHECK_THROWS_WITH(parse_markups_json(R"({"points": []})", "a.json"),
                    Catch::Contains("a.json: markups must be an array"));
  CHECK_THROWS_WITH(
      parse_markups_json(R"({"markups":[{"controlPoints":[{"position":[1,2,3]},{"position":[1,2]}]}]})", "b.json"),
      Catch::Contains("b.json: markups[0].controlPoints[1].position must be an array of 3 numbers"));
  CHECK_THROWS_WITH(parse_markups_json(R"({"markups":[{"coordinateSystem":"XYZ","controlPoints":[]}]})", "c.json"),
                    Catch::Contains("markups[0].coordinateSystem is XYZ"));
  CHECK_THROWS_WITH(parse_markups_json(R"({"markups":[{"coordinateUnits":"cm","controlPoints":[]}]})", "d.json"),
                    Catch::Contains("coordinateUnits is cm"));

  CHECK_THROWS_WITH(parse_markups_fcsv("# CoordinateSystem = LPS\n1,2,3,4\n1,2,abc,4\n", "e.fcsv"),
                    Catch::Contains("e.fcsv line 3") && Catch::Contains("field y = 'abc'"));
  CHECK_THROWS_WITH(parse_markups_fcsv("# CoordinateSystem = LPS\n1,2\n", "f.fcsv"),
                    Catch::Contains("f.fcsv line 2: 2 fields"));
  CHECK_THROWS_WITH(parse_markups_fcsv("# Markups fiducial file version = 4.11\n1,2,3,4\n", "g.fcsv"),
                    Catch::Contains("g.fcsv line 2") && Catch::Contains("CoordinateSystem"));
  CHECK_THROWS_WITH(parse_markups_fcsv("# CoordinateSystem = 2\n", "h.fcsv"),
                    Catch::Contains("h.fcsv line 1: CoordinateSystem = '2'"));
  CHECK_THROWS_WITH(parse_markups_fcsv("# CoordinateSystem = RAS\n# columns = id,x,y\n", "i.fcsv"),
                    Catch::Contains("lacks x, y or z"));
  CHECK_THROWS_WITH(read_markups(dir.path / "absent.fcsv"), Catch::Contains("absent.fcsv: cannot open"));
  CHECK_THROWS_WITH(read_markups(dir.write("points.txt", "")), Catch::Contains("unknown markups format '.txt'"));
}

TEST_CASE("pairing by label keeps the first list's order and reports the unpaired", "[markups]") {
  const MarkupsPointList preop = parse_markups_fcsv(
      "# CoordinateSystem = RAS\n"
      "1,0,0,0,0,0,0,1,1,1,0,A,,\n"
      "2,1,0,0,0,0,0,1,1,1,0,B,,\n"
      "3,2,0,0,0,0,0,1,1,1,0,C,,\n",
      "preop.fcsv");
  const MarkupsPointList intraop = parse_markups_json(
      R"({"markups":[{"coordinateSystem":"RAS","controlPoints":[
        {"label":"D","position":[9,9,9]},{"label":"C","position":[2,0,-4]},{"label":"A","position":[0,0,-3]}]}]})",
      "intraop.mrk.json");
  const LabelPairs pairs = pair_by_label(preop, intraop);
  REQUIRE(pairs.labels == std::vector<std::string>{"A", "C"});
  CHECK(pairs.first_ras_mm.row(1) == Eigen::RowVector3d(2, 0, 0));
  CHECK(pairs.second_ras_mm.row(1) == Eigen::RowVector3d(2, 0, -4));
  CHECK(pairs.second_ras_mm.row(0) == Eigen::RowVector3d(0, 0, -3));
  CHECK(pairs.only_in_first == std::vector<std::string>{"B"});
  CHECK(pairs.only_in_second == std::vector<std::string>{"D"});

  const MarkupsPointList twice = parse_markups_json(
      R"({"markups":[{"controlPoints":[{"label":"A","position":[0,0,0]},{"label":"A","position":[1,0,0]}]}]})",
      "twice.json");
  CHECK_THROWS_WITH(pair_by_label(preop, twice), Catch::Contains("twice.json: label 'A' is used by more than one"));
  const MarkupsPointList unlabeled =
      parse_markups_json(R"({"markups":[{"controlPoints":[{"position":[0,0,0]}]}]})", "unlabeled.json");
  CHECK_THROWS_WITH(pair_by_label(unlabeled, preop), Catch::Contains("unlabeled.json: point 0 has no label"));
}
