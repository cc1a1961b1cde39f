#include "cli/command_line.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#ifndef BRAINSHIFT_DEFAULT_CONFIG
#error "BRAINSHIFT_DEFAULT_CONFIG must name the default parameter file"
#endif

namespace brainshift::cli {

Arguments::Arguments(const std::vector<std::string>& args) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("--", 0) != 0) {
      positional_.push_back(a);
      continue;
    }
    const auto eq = a.find('=');
    if (eq != std::string::npos) {
      flags_[a.substr(2, eq - 2)].push_back(a.substr(eq + 1));
    } else if (a == "--help" || a == "--json" || i + 1 >= args.size() || args[i + 1].rfind("--", 0) == 0) {
      flags_[a.substr(2)].push_back("");  // a switch
    } else {
      flags_[a.substr(2)].push_back(args[++i]);
    }
  }
}

bool Arguments::has(const std::string& flag) const { return flags_.count(flag) > 0; }

std::string Arguments::get(const std::string& flag, const std::string& fallback) const {
  const auto it = flags_.find(flag);
  return it == flags_.end() ? fallback : it->second.back();
}

namespace {

// Parses the whole of `text` with `parse` (std::stod or std::stoi), or throws naming
// the flag and what it should have been.
template <class T, class Parse>
T parse_flag(const std::string& flag, const std::string& text, Parse parse, const char* what) {
  std::size_t used = 0;
  try {
    const T value = parse(text, &used);
    if (used == text.size()) return value;
  } catch (const std::exception&) {
  }
  throw std::invalid_argument("--" + flag + ": '" + text + "' is not " + what);
}

}  // namespace

double Arguments::get_double(const std::string& flag, double fallback) const {
  if (!has(flag)) return fallback;
  return parse_flag<double>(flag, get(flag, ""), [](const std::string& s, std::size_t* i) { return std::stod(s, i); },
                            "a number");
}

std::vector<double> Arguments::get_doubles(const std::string& flag, const std::string& fallback) const {
  const std::string text = get(flag, fallback);
  std::vector<double> values;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    values.push_back(parse_flag<double>(flag, text.substr(start, comma - start),
                                        [](const std::string& s, std::size_t* i) { return std::stod(s, i); },
                                        "a list of numbers"));
    start = comma + 1;
  }
  return values;
}

int Arguments::get_int(const std::string& flag, int fallback) const {
  if (!has(flag)) return fallback;
  return parse_flag<int>(flag, get(flag, ""), [](const std::string& s, std::size_t* i) { return std::stoi(s, i); },
                         "an integer");
}

const std::vector<std::string>& Arguments::all(const std::string& flag) const {
  static const std::vector<std::string> none;
  const auto it = flags_.find(flag);
  return it == flags_.end() ? none : it->second;
}

void Arguments::check_known(const std::vector<std::string>& known) const {
  for (const auto& [flag, values] : flags_) {
    bool ok = false;
    for (const auto& k : known) ok = ok || k == flag;
    if (!ok) throw std::invalid_argument("unknown option --" + flag + " (see --help)");
  }
}

std::string default_config_path() { return BRAINSHIFT_DEFAULT_CONFIG; }

Parameters load_parameters(const Arguments& args) {
  Parameters p;
  if (args.has("config")) {
    p = load_parameters_yaml(args.get("config", ""));
  } else if (std::filesystem::exists(default_config_path())) {
    p = load_parameters_yaml(default_config_path());
  }
  for (const std::string& assignment : args.all("set")) apply_parameter_override(p, assignment);
  return p;
}

}  // namespace brainshift::cli
