#include "host/cli/args.h"

#include <cmath>

namespace semfuse::host {

void ArgParser::parse(int argc, char** argv, int first) {
  for (int i = first; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.size() > 2 && arg.rfind("--", 0) == 0) {
      std::string name = arg, value;
      bool inline_value = false;
      if (auto eq = arg.find('='); eq != std::string::npos) {
        name = arg.substr(0, eq);
        value = arg.substr(eq + 1);
        inline_value = true;
      }
      if (auto f = flags_.find(name); f != flags_.end()) {
        if (inline_value) throw UsageError(command_ + ": " + name + " takes no value");
        *f->second = true;
        continue;
      }
      auto o = options_.find(name);
      if (o == options_.end()) throw UsageError(command_ + ": unknown option " + name + " (see --help)");
      if (!inline_value) {
        if (i + 1 >= argc) throw UsageError(command_ + ": " + name + " needs a value");
        value = argv[++i];
      }
      *o->second = value;
    } else if (arg.size() == 2 && arg[0] == '-' && arg[1] != '-') {
      // Short aliases: -o for --output, -h for --help.
      const std::string alias = arg == "-o" ? "--output" : arg == "-h" ? "--help" : "";
      if (alias == "--help" && flags_.count(alias)) {
        *flags_[alias] = true;
      } else if (!alias.empty() && options_.count(alias)) {
        if (i + 1 >= argc) throw UsageError(command_ + ": " + arg + " needs a value");
        *options_[alias] = argv[++i];
      } else {
        throw UsageError(command_ + ": unknown option " + arg + " (see --help)");
      }
    } else {
      positionals_.push_back(arg);
    }
  }
}

double parse_number(const std::string& option, const std::string& text) {
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw UsageError(option + ": '" + text + "' is not a number");
  }
}

uint64_t parse_memory_size(const std::string& option, const std::string& text) {
  if (text.empty()) throw UsageError(option + ": empty size");
  double scale = 1024.0 * 1024.0;
  std::string number = text;
  const char unit = static_cast<char>(std::toupper(static_cast<unsigned char>(text.back())));
  if (unit == 'K' || unit == 'M' || unit == 'G' || unit == 'T') {
    number = text.substr(0, text.size() - 1);
    scale = unit == 'K' ? 1024.0 : unit == 'M' ? 1024.0 * 1024 : unit == 'G' ? 1024.0 * 1024 * 1024 : 1024.0 * 1024 * 1024 * 1024;
  }
  const double v = parse_number(option, number);
  if (v <= 0) throw UsageError(option + ": size must be positive");
  return static_cast<uint64_t>(v * scale);
}

}  // namespace semfuse::host
