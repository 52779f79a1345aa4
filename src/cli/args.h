// A small declarative command-line parser for the dtcl subcommands.
//
//   ArgParser p("train", "train a model from a config");
//   p.positional("CONFIG", "config file");
//   p.option("--work-dir", "DIR", "output directory", "");
//   p.multi("--set", "KEY=VALUE", "override a config key (repeatable)");
//   p.flag("--quiet", "print warnings and errors only");
//   if (!p.parse(args)) return 0;   // --help was printed
//   std::string cfg = p.pos(0);
//
// Unknown options, missing values and missing positionals throw
// dtcl::Error(kUsage) naming the option; the help text lists every option.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace dtcl::cli {

class ArgParser {
 public:
  ArgParser(std::string command, std::string summary);

  void positional(const std::string& name, const std::string& help, bool required = true);
  void option(const std::string& name, const std::string& metavar, const std::string& help,
              const std::string& default_value = "");
  void multi(const std::string& name, const std::string& metavar, const std::string& help);
  void flag(const std::string& name, const std::string& help);
  /// Adds --set, --quiet and --threads, shared by every config-driven command.
  void common_config_options();

  /// Parses; returns false (after printing help to stdout) for -h/--help.
  bool parse(const std::vector<std::string>& args);

  std::string get(const std::string& name) const;
  int get_int(const std::string& name) const;
  double get_double(const std::string& name) const;
  bool has(const std::string& name) const;  ///< flag given / option set
  /// The option's value split at commas, empty items dropped.
  std::vector<std::string> get_list(const std::string& name) const;
  std::vector<std::string> all(const std::string& name) const;
  std::string pos(size_t i) const;
  size_t num_pos() const { return pos_values_.size(); }

  std::string help() const;
  const std::string& command() const { return command_; }

 private:
  enum class Kind { kOption, kMulti, kFlag };
  struct Spec {
    std::string name, metavar, help, default_value;
    Kind kind;
  };
  struct Pos {
    std::string name, help;
    bool required;
  };
  const Spec* find(const std::string& name) const;

  std::string command_, summary_;
  std::vector<Spec> specs_;
  std::vector<Pos> positionals_;
  std::map<std::string, std::vector<std::string>> values_;
  std::vector<std::string> pos_values_;
};

/// Applies the shared options (--quiet, --threads) to the process.
void apply_common_options(const ArgParser& p);

}  // namespace dtcl::cli
