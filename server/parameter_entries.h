// Parameters as flat "section.key" -> value text pairs, for the GetParameters and
// SetParameters commands (the same keys as config/brainshift.yaml and --set).
//
// apply_parameter_changes applies a whole set of changes or none: every key is checked
// (unknown keys and out-of-range values are refused with core/parameters.h's message), and
// a key that needs a model rebuild (pipeline.h: needs_model_rebuild) is refused unless
// `allow_rebuild` is set, naming the key.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/parameters.h"

namespace brainshift::server {

using ParameterEntries = std::vector<std::pair<std::string, std::string>>;

ParameterEntries parameter_entries(const Parameters& parameters);

struct ParameterChangeOutcome {
  Parameters parameters;                   // the changed set
  std::vector<std::string> rebuild_keys;   // changed keys that need a model rebuild
};

// Throws std::invalid_argument naming the offending key or value.
ParameterChangeOutcome apply_parameter_changes(const Parameters& current, const ParameterEntries& changes,
                                               bool allow_rebuild);

}  // namespace brainshift::server
