// Reading 3D Slicer markups point lists (landmarks, delineated structures) into patient
// RAS millimetres, and pairing two lists by label (preop vs intraop landmarks of the
// validation, §7.3.1, Tables 3, 5).
//
// Formats:
//  - .mrk.json (Slicer >= 4.11, markups schema v1.0.x): {"markups": [{"coordinateSystem":
//    "LPS" | "RAS", "coordinateUnits": "mm" | "um", "controlPoints": [{"label",
//    "position": [x, y, z], "positionStatus"}]}]}. Every markup of the file contributes
//    its control points, in file order. A missing coordinateSystem is LPS and missing
//    units are mm (the schema's defaults). Points whose positionStatus is "undefined" or
//    "preview" have no placed position: they are skipped and counted.
//  - .fcsv (Slicer fiducial CSV): '#' header lines, among them "# CoordinateSystem = X"
//    with X = RAS | LPS | 0 (RAS) | 1 (LPS) - required, since a file without it cannot
//    be told apart - and optionally "# columns = id,x,y,z,...,label,..." naming the
//    columns; without it the Slicer 4.x layout id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,
//    desc,associatedNodeID is assumed. Fields may be double-quoted ("" is a quote).
// LPS -> RAS negates x and y. Malformed input throws std::invalid_argument naming the
// file and the line (fcsv) or the JSON path of the field (json); a file that cannot be
// opened throws std::runtime_error naming it.
#pragma once

#include "core/geometry.h"

#include <filesystem>
#include <string>
#include <vector>

namespace brainshift {

struct MarkupsPointList {
  std::string source;               // where the points came from (file path or caller's name)
  std::vector<std::string> labels;  // per point, "" when the file gives none
  Positions points_ras_mm;          // #P x 3, patient RAS mm
  int skipped_unplaced = 0;         // json points with positionStatus "undefined" / "preview"
};

// Parses file content; `source` names it in error messages.
MarkupsPointList parse_markups_json(const std::string& text, const std::string& source);
MarkupsPointList parse_markups_fcsv(const std::string& text, const std::string& source);

// Reads a file, the format chosen by its name: *.json (including *.mrk.json) or *.fcsv.
MarkupsPointList read_markups(const std::filesystem::path& path);

struct LabelPairs {
  std::vector<std::string> labels;  // the labels found in both lists, in the first list's order
  Positions first_ras_mm;           // #L x 3, row i has labels[i]
  Positions second_ras_mm;          // #L x 3
  std::vector<std::string> only_in_first;
  std::vector<std::string> only_in_second;
};

// Pairs points with equal labels. Throws std::invalid_argument when a list has an
// empty or a repeated label, naming it and the list's source.
LabelPairs pair_by_label(const MarkupsPointList& first, const MarkupsPointList& second);

}  // namespace brainshift
