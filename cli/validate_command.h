// `brainshift validate --suite NAME --out DIR`: the validation suite (issue 13). Every case
// of the suite is generated from its row of the suite definition (phantom kind, seed,
// site, hemisphere, truth family, amplitude), its model built once, and registered by
// each method: ours (the biomechanical default), rigid (vessel ICP) and elastix (MI,
// `--no-elastix`: "not run"). Each (case, method) is scored by cli/case_scoring.h and its
// row kept in DIR/results/<case>.<method>.json, written atomically: a rerun computes only
// the rows that are missing (resume), with the phantoms and models cached in DIR/cases,
// under the same parameters only (DIR/parameters.yaml; other ones are refused).
// Then DIR/validation.csv and validation.md (one row per case and method: vessel, tumor,
// structure and dense-field residuals, % corrected, status, intraop and preop time), a
// summary per method (% corrected defined once: per case 100 (before - after) / before,
// averaged over the cases, with the worst case beside it), the realism checks (the rigid
// baseline and rigid floor on the FE cases; the MRA and Doppler skeletons against the true
// tree, intraop/ground_truth.h match_skeleton), and a chart (validation.png, Debian's
// matplotlib). Exit 0 when every row is filled, 1 otherwise.
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

extern const char* const kValidateHelp;
int run_validate(const Arguments& args);

}  // namespace brainshift::cli
