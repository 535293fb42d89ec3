#pragma once
// A small command-line parser: declared options (--name VALUE or
// --name=VALUE), flags, positionals, and one clear error for anything else.

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace semfuse::host {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ArgParser {
 public:
  explicit ArgParser(std::string command) : command_(std::move(command)) {}

  void option(const std::string& name, std::string* value) { options_[name] = value; }
  void flag(const std::string& name, bool* value) { flags_[name] = value; }
  // Parses argv[first..]; throws UsageError naming the bad argument.
  void parse(int argc, char** argv, int first);
  const std::vector<std::string>& positionals() const { return positionals_; }

 private:
  std::string command_;
  std::map<std::string, std::string*> options_;
  std::map<std::string, bool*> flags_;
  std::vector<std::string> positionals_;
};

double parse_number(const std::string& option, const std::string& text);
// "512M", "4G", "1.5G" or a plain number of MiB, in bytes.
uint64_t parse_memory_size(const std::string& option, const std::string& text);

}  // namespace semfuse::host
