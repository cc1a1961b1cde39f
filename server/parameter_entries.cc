#include "server/parameter_entries.h"

#include <stdexcept>
#include <yaml-cpp/yaml.h>

#include "server/pipeline.h"

namespace brainshift::server {

ParameterEntries parameter_entries(const Parameters& parameters) {
  ParameterEntries out;
  const YAML::Node root = YAML::Load(to_yaml(parameters));
  for (const auto& section : root) {
    for (const auto& entry : section.second) {
      out.emplace_back(section.first.as<std::string>() + "." + entry.first.as<std::string>(),
                       entry.second.as<std::string>());
    }
  }
  return out;
}

ParameterChangeOutcome apply_parameter_changes(const Parameters& current, const ParameterEntries& changes,
                                               bool allow_rebuild) {
  ParameterChangeOutcome outcome{current, {}};
  for (const auto& [key, value] : changes) {
    apply_parameter_override(outcome.parameters, key + "=" + value);
    if (needs_model_rebuild(key)) {
      if (!allow_rebuild) {
        throw std::invalid_argument("parameter '" + key +
                                    "' needs a model rebuild (new precomputation); send it with Rebuild=\"true\" "
                                    "to rebuild the model, or with BuildModel");
      }
      outcome.rebuild_keys.push_back(key);
    }
  }
  return outcome;
}

}  // namespace brainshift::server
