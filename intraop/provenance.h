// The provenance sidecar of one registration (provenance.json): what went in (input and
// bundle checksums, parameters, software version), what each stage took, and the solve
// report a user needs to trust or distrust the result: constraint counts per kind,
// outliers rejected, forces at the bound, convergence, and the warnings (too sparse
// data, divergence, fallback). Times in s, distances in mm, forces in N.
#pragma once

#include "core/parameters.h"
#include "intraop/intraop_outputs.h"
#include "intraop/intraop_registration.h"
#include "intraop/us_extraction.h"

#include <map>
#include <string>

namespace brainshift {

struct ProvenanceInputs {
  std::string case_id;
  std::map<std::string, std::string> input_sha256;  // role -> hex digest (doppler, bmode, ...)
  std::string bundle_path;
  std::string bundle_sha256;
  double load_seconds = 0;  // reading volumes and bundle, preparing the engine (not intraop)
};

// One JSON object (pretty-printed). Keys: software_version, case_id, method, inputs,
// bundle, parameters_yaml, extraction, registration (status, steps, constraints, warnings,
// ...), stages [{name, seconds, summary}] (the last one "write", the file writing),
// intraop_seconds (sum of the stages: from volumes loaded to outputs written).
std::string provenance_json(const ProvenanceInputs& inputs, const Parameters& parameters,
                            const UsExtraction& extraction, const IntraopResult& result,
                            const IntraopOutputs& outputs, double write_seconds = 0);

// Sum of the stage times of extraction, registration and outputs (s).
double intraop_seconds(const UsExtraction& extraction, const IntraopResult& result, const IntraopOutputs& outputs);

}  // namespace brainshift
