#include "host/cli/command_line.h"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>
#include <vector>

namespace semfuse::host {
namespace {

constexpr size_t kOptionColumn = 27;  // where an option's help starts
constexpr size_t kLineWidth = 100;    // where --help wraps an option's help
constexpr size_t kHeadingWidth = 80;  // and a group's heading

// `text` broken at spaces into lines of at most `width` characters (longer
// words stay whole); its own line breaks are kept.
std::string wrap(const std::string& text, size_t width) {
  std::string out, line;
  std::istringstream lines(text);
  for (std::string given; std::getline(lines, given);) {
    const size_t indent = given.find_first_not_of(' ');
    const std::string lead = indent == std::string::npos ? "" : given.substr(0, indent);
    // Words, with a range's ".." kept between its ends: "1 .. 16".
    std::vector<std::string> words;
    std::istringstream split(given);
    for (std::string word; split >> word;) {
      if (!words.empty() && (word == ".." || words.back().ends_with(" .."))) {
        words.back() += " " + word;
      } else {
        words.push_back(word);
      }
    }
    line = lead;
    for (const std::string& word : words) {
      if (line.size() > lead.size() && line.size() + 1 + word.size() > width) {
        out += line + "\n";
        line = lead;
      }
      line += (line.size() > lead.size() ? " " : "") + word;
    }
    out += line + "\n";
  }
  if (!out.empty()) out.pop_back();
  return out;
}

// "-o, --output"
std::string option_names(const CLI::Option* opt) {
  std::string names;
  for (const std::string& s : opt->get_snames()) names += (names.empty() ? "-" : ", -") + s;
  for (const std::string& l : opt->get_lnames()) names += (names.empty() ? "--" : ", --") + l;
  return names;
}

// CLI11 gives an option's type name followed by its validators'
// descriptions, each after a ':': "M:0.005 .. 0.1".
std::vector<std::string> type_name_parts(const CLI::Option* opt) {
  std::vector<std::string> parts(1);
  for (const char c : opt->get_type_name()) {
    if (c == ':') {
      parts.emplace_back();
    } else {
      parts.back() += c;
    }
  }
  return parts;
}

// The value's placeholder ("M", "DIR"): its type name, or its option text
// where the placeholder holds a ':' ("START:END:STEP"); none for a flag.
std::string metavar(const CLI::Option* opt) {
  if (opt->get_type_size() == 0) return "";
  return opt->get_option_text().empty() ? type_name_parts(opt)[0] : opt->get_option_text();
}

bool is_positional(const CLI::Option* opt) { return opt->get_positional() && !opt->nonpositional(); }

// The help text and, in brackets, what the declaration says besides:
// "voxel edge in metres (0.005 .. 0.1; default 0.02)".
std::string option_help(const CLI::Option* opt) {
  std::vector<std::string> notes;
  const std::vector<std::string> parts = type_name_parts(opt);
  if (opt->get_type_size() != 0) notes.insert(notes.end(), parts.begin() + 1, parts.end());
  if (!opt->get_default_str().empty()) notes.push_back("default " + opt->get_default_str());
  if (opt->get_required() && !is_positional(opt)) notes.push_back("required");
  for (const CLI::Option* needed : opt->get_needs()) notes.push_back("with " + option_names(needed));
  std::string text = opt->get_description();
  if (!notes.empty()) {
    text += " (";
    for (size_t i = 0; i < notes.size(); ++i) text += (i ? "; " : "") + notes[i];
    text += ")";
  }
  return wrap(text, kLineWidth - kOptionColumn);
}

// What follows the program's name in its usage line: the positionals, the
// required options with their values, COMMAND when it has commands, and
// [options] when there are others: " SCAN -o OUT [options]".
std::string synopsis(const CLI::App* app) {
  std::string text;
  bool optional = false;
  for (const CLI::Option* opt : app->get_options()) {
    if (is_positional(opt)) text += " " + opt->get_name(true, false);
  }
  for (const CLI::Option* opt : app->get_options()) {
    if (is_positional(opt)) continue;
    if (!opt->get_required()) {
      optional = true;
      continue;
    }
    const std::string name = opt->get_snames().empty() ? "--" + opt->get_lnames()[0] : "-" + opt->get_snames()[0];
    text += " " + name + (metavar(opt).empty() ? "" : " " + metavar(opt));
  }
  if (!app->get_subcommands({}).empty()) text += " COMMAND";
  return optional ? text + " [options]" : text;
}

// --help from the declarations: the usage line, the program's or command's
// paragraphs, its arguments and options by group (with ranges, defaults
// and requirements), its commands with their summaries, the footer.
class HelpFormatter : public CLI::Formatter {
 public:
  void set_summary(const CLI::App* command, std::string summary) { summaries_[command] = std::move(summary); }

  std::string make_help(const CLI::App* app, std::string name, CLI::AppFormatMode) const override {
    std::ostringstream out;
    out << "usage: " << name << synopsis(app) << "\n";
    if (!app->get_description().empty()) out << "\n" << app->get_description() << "\n";
    const std::vector<const CLI::Option*> positionals = app->get_options(is_positional);
    if (!positionals.empty()) {
      out << "\narguments:\n";
      for (const CLI::Option* opt : positionals) {
        CLI::detail::format_help(out, opt->get_name(true, false), option_help(opt), kOptionColumn);
      }
    }
    for (const std::string& group : app->get_groups()) {
      const std::vector<const CLI::Option*> options =
          app->get_options([&](const CLI::Option* opt) { return !is_positional(opt) && opt->get_group() == group; });
      if (group.empty() || options.empty()) continue;
      out << "\n" << wrap(group + ":", kHeadingWidth) << "\n";
      for (const CLI::Option* opt : options) {
        const std::string value = metavar(opt);
        CLI::detail::format_help(out, option_names(opt) + (value.empty() ? "" : " " + value), option_help(opt),
                                 kOptionColumn);
      }
    }
    const std::vector<const CLI::App*> commands = app->get_subcommands({});
    if (!commands.empty()) {
      size_t column = 0;
      for (const CLI::App* command : commands) column = std::max(column, command_line(command).size() + 4);
      out << "\ncommands:\n";
      for (const CLI::App* command : commands) {
        const auto summary = summaries_.find(command);
        CLI::detail::format_help(out, command_line(command),
                                 wrap(summary == summaries_.end() ? "" : summary->second, kLineWidth - column), column);
      }
    }
    if (!app->get_footer().empty()) out << "\n" << app->get_footer() << "\n";
    return out.str();
  }

 private:
  // "reconstruct SCAN -o OUT": a command as the program's --help lists it.
  static std::string command_line(const CLI::App* command) {
    std::string text = command->get_name() + synopsis(command);
    const std::string options = " [options]";
    if (text.size() >= options.size() && text.compare(text.size() - options.size(), options.size(), options) == 0) {
      text.erase(text.size() - options.size());
    }
    return text;
  }

  std::map<const CLI::App*, std::string> summaries_;
};

}  // namespace

CommandLine::CommandLine(const std::string& program, const std::string& about) : app_(about, program) {
  app_.formatter(std::make_shared<HelpFormatter>());
  // Every option shows its variable's value at declaration as its default;
  // a repeated option takes the last value given.
  app_.option_defaults()->group("options")->always_capture_default()->multi_option_policy(
      CLI::MultiOptionPolicy::TakeLast);
  app_.set_help_flag("-h,--help", "this help");
}

CLI::App& CommandLine::add_command(const std::string& name, const std::string& summary, const std::string& about,
                                   Body body) {
  CLI::App* command = app_.add_subcommand(name, about);
  command->group("commands");
  command->footer("");
  // A command's help flag is made before it inherits the option defaults.
  command->set_help_flag("-h,--help", "this help");
  std::static_pointer_cast<HelpFormatter>(app_.get_formatter())->set_summary(command, summary);
  app_.require_subcommand(1);
  bodies_[command] = std::move(body);
  return *command;
}

std::string CommandLine::chosen_name() const {
  const std::vector<CLI::App*> chosen = app_.get_subcommands();
  return chosen.empty() ? app_.get_name() : app_.get_name() + " " + chosen[0]->get_name();
}

int CommandLine::usage_error(const std::string& message) const {
  std::string text = message;
  // CLI11 puts the option's name before its validator's message; a parser
  // whose messages name the option already (FrameSelection::parse,
  // apply_crf_setting) would show it twice.
  if (const size_t colon = text.find(": ");
      colon != std::string::npos && colon > 0 && text.compare(colon + 2, colon, text, 0, colon) == 0) {
    text.erase(0, colon + 2);
  }
  for (char& c : text) {
    if (c == '\n') c = ' ';
  }
  std::fprintf(stderr, "%s: %s (see --help)\n", chosen_name().c_str(), text.c_str());
  return 2;
}

std::optional<int> CommandLine::parse(int argc, char** argv) {
  try {
    app_.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::CallForHelp&) {
    std::fputs(app_.help().c_str(), stdout);
    std::fflush(stdout);
    return 0;
  } catch (const CLI::CallForVersion& e) {
    std::printf("%s\n", e.what());
    return 0;
  } catch (const CLI::ArgumentMismatch& e) {
    // "--voxel-size: 1 required M:0.005 .. 0.1 missing" says the type's name
    // where the user wants the option's.
    const std::string what = e.what();
    const size_t colon = what.find(": ");
    return usage_error(
        colon != std::string::npos && what.ends_with(" missing") ? what.substr(0, colon) + " needs a value" : what);
  } catch (const CLI::RequiredError& e) {
    if (!bodies_.empty() && app_.get_subcommands().empty()) return usage_error("no command given");
    return usage_error(e.what());
  } catch (const CLI::ParseError& e) {
    return usage_error(e.what());
  }
}

int CommandLine::run(int argc, char** argv) {
  if (argc < 2 && !bodies_.empty()) {
    std::fputs(app_.help().c_str(), stderr);
    return 2;
  }
  // CLI11 would only say that a command is required.
  if (!bodies_.empty() && argc >= 2 && argv[1][0] != '-' &&
      std::none_of(bodies_.begin(), bodies_.end(), [&](const auto& b) { return b.first->get_name() == argv[1]; })) {
    return usage_error("unknown command '" + std::string(argv[1]) + "'");
  }
  if (const std::optional<int> status = parse(argc, argv)) return *status;
  const std::vector<CLI::App*> chosen = app_.get_subcommands();
  const auto body = bodies_.find(chosen.empty() ? &app_ : chosen[0]);
  if (body == bodies_.end()) return usage_error("no command given");
  try {
    return body->second();
  } catch (const UsageError& e) {
    return usage_error(e.what());
  }
}

CLI::Validator parsed_by(std::function<void(const std::string&)> parse, const std::string& description) {
  return CLI::Validator(
      [parse = std::move(parse)](std::string& text) -> std::string {
        try {
          parse(text);
          return {};
        } catch (const std::invalid_argument& e) {
          return e.what();
        }
      },
      description);
}

uint64_t parse_memory_size(const std::string& text) {
  if (text.empty()) throw std::invalid_argument("empty size");
  double scale = 1024.0 * 1024.0;
  std::string number = text;
  const char unit = static_cast<char>(std::toupper(static_cast<unsigned char>(text.back())));
  if (unit == 'K' || unit == 'M' || unit == 'G' || unit == 'T') {
    number = text.substr(0, text.size() - 1);
    scale = unit == 'K'   ? 1024.0
            : unit == 'M' ? 1024.0 * 1024
            : unit == 'G' ? 1024.0 * 1024 * 1024
                          : 1024.0 * 1024 * 1024 * 1024;
  }
  size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(number, &used);
  } catch (const std::exception&) {
    used = std::string::npos;
  }
  if (used != number.size() || !std::isfinite(v)) throw std::invalid_argument("'" + number + "' is not a number");
  if (v <= 0) throw std::invalid_argument("size must be positive");
  const double bytes = v * scale;
  if (bytes >= 18446744073709551616.0) throw std::invalid_argument("'" + text + "' is more than 16 EiB");
  return static_cast<uint64_t>(bytes);
}

}  // namespace semfuse::host
