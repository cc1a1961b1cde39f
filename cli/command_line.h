// Minimal command-line parsing shared by the brainshift subcommands: flags of the
// form --name value or --name=value, repeatable --set key=value overrides, and the
// parameter file (--config FILE, else the default config/brainshift.yaml).
#pragma once

#include "core/parameters.h"

#include <map>
#include <string>
#include <vector>

namespace brainshift::cli {

class Arguments {
 public:
  // argv after the subcommand words. Throws std::invalid_argument on a malformed flag.
  Arguments(const std::vector<std::string>& args);
  bool has(const std::string& flag) const;
  std::string get(const std::string& flag, const std::string& fallback) const;
  double get_double(const std::string& flag, double fallback) const;
  // A comma-separated list of numbers (fallback when the flag is absent); throws
  // std::invalid_argument naming the flag on an empty list or an item that is not a number.
  std::vector<double> get_doubles(const std::string& flag, const std::string& fallback) const;
  int get_int(const std::string& flag, int fallback) const;
  const std::vector<std::string>& all(const std::string& flag) const;
  const std::vector<std::string>& positional() const { return positional_; }
  // Throws std::invalid_argument naming the first flag not in `known`.
  void check_known(const std::vector<std::string>& known) const;

 private:
  std::map<std::string, std::vector<std::string>> flags_;
  std::vector<std::string> positional_;
};

// The parameter file given by --config, or the default one, then --set overrides.
Parameters load_parameters(const Arguments& args);

// The default parameter file (config/brainshift.yaml of the source tree).
std::string default_config_path();

}  // namespace brainshift::cli
