#include "cli/args.h"

#include <iostream>
#include <sstream>

#include "core/config/schema.h"
#include "core/error.h"
#include "core/log.h"
#include "core/threads.h"

namespace dtcl::cli {

ArgParser::ArgParser(std::string command, std::string summary)
    : command_(std::move(command)), summary_(std::move(summary)) {
  flag("--help", "show this help");
}

void ArgParser::positional(const std::string& name, const std::string& help, bool required) {
  positionals_.push_back({name, help, required});
}
void ArgParser::option(const std::string& name, const std::string& metavar, const std::string& help,
                       const std::string& default_value) {
  specs_.push_back({name, metavar, help, default_value, Kind::kOption});
}
void ArgParser::multi(const std::string& name, const std::string& metavar,
                      const std::string& help) {
  specs_.push_back({name, metavar, help, "", Kind::kMulti});
}
void ArgParser::flag(const std::string& name, const std::string& help) {
  specs_.push_back({name, "", help, "", Kind::kFlag});
}

void ArgParser::common_config_options() {
  multi("--set", "KEY=VALUE", "override a config key, e.g. train.epochs=2 (repeatable)");
  option("--threads", "N", "intra-op threads (0 = all cores)", "");
  flag("--quiet", "print warnings and errors only (CI)");
}

const ArgParser::Spec* ArgParser::find(const std::string& name) const {
  for (const auto& s : specs_)
    if (s.name == name) return &s;
  return nullptr;
}

bool ArgParser::parse(const std::vector<std::string>& args) {
  for (size_t i = 0; i < args.size(); ++i) {
    std::string a = args[i];
    if (a == "-h") a = "--help";
    if (a.size() > 2 && a.rfind("--", 0) == 0) {
      std::string value;
      bool inline_value = false;
      const auto eq = a.find('=');
      if (eq != std::string::npos) {
        value = a.substr(eq + 1);
        a = a.substr(0, eq);
        inline_value = true;
      }
      const Spec* s = find(a);
      if (!s) {
        std::vector<std::string> names;
        for (const auto& sp : specs_) names.push_back(sp.name);
        // Options are short and share the "--" prefix: a fixed bound of 3 edits.
        const std::string best = config::detail::closest(a, names, 3);
        DTCL_FAIL(ErrorKind::kUsage, a, "unknown option for 'dtcl ", command_, "'",
                  best.empty() ? std::string() : " (did you mean " + best + "?)", "; see dtcl ",
                  command_, " --help");
      }
      if (s->kind == Kind::kFlag) {
        DTCL_CHECK(!inline_value, ErrorKind::kUsage, a, "is a flag and takes no value");
        if (a == "--help") {
          std::cout << help();
          return false;
        }
        values_[a].push_back("1");
        continue;
      }
      if (!inline_value) {
        DTCL_CHECK(i + 1 < args.size(), ErrorKind::kUsage, a, "expects a value ", s->metavar);
        value = args[++i];
      }
      if (s->kind == Kind::kOption) values_[a].clear();
      values_[a].push_back(value);
    } else {
      pos_values_.push_back(a);
    }
  }
  size_t required = 0;
  for (const auto& p : positionals_) required += p.required ? 1 : 0;
  DTCL_CHECK(pos_values_.size() >= required, ErrorKind::kUsage, command_, "missing argument ",
             positionals_[std::min(pos_values_.size(), positionals_.size() - 1)].name,
             "; see dtcl ", command_, " --help");
  DTCL_CHECK(pos_values_.size() <= positionals_.size(), ErrorKind::kUsage, command_,
             "unexpected argument '", pos_values_.back(), "'; see dtcl ", command_, " --help");
  return true;
}

std::string ArgParser::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it != values_.end() && !it->second.empty()) return it->second.back();
  const Spec* s = find(name);
  return s ? s->default_value : std::string();
}

std::vector<std::string> ArgParser::get_list(const std::string& name) const {
  std::vector<std::string> out;
  std::stringstream ss(get(name));
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

namespace {

// The whole of `v` parsed by `parse` (std::stoi-like: value, characters used),
// else a usage error naming the option and what was `expected`.
template <typename Parse>
auto parse_whole(const std::string& name, const std::string& v, Parse parse, const char* expected)
    -> decltype(parse(v, nullptr)) {
  try {
    size_t pos = 0;
    const auto r = parse(v, &pos);
    if (pos == v.size()) return r;
  } catch (...) {
  }
  DTCL_FAIL(ErrorKind::kUsage, name, "expected ", expected, ", got '", v, "'");
}

}  // namespace

int ArgParser::get_int(const std::string& name) const {
  return parse_whole(
      name, get(name), [](const std::string& v, size_t* pos) { return std::stoi(v, pos); },
      "an integer");
}

double ArgParser::get_double(const std::string& name) const {
  return parse_whole(
      name, get(name), [](const std::string& v, size_t* pos) { return std::stod(v, pos); },
      "a number");
}

bool ArgParser::has(const std::string& name) const {
  auto it = values_.find(name);
  return it != values_.end() && !it->second.empty();
}

std::vector<std::string> ArgParser::all(const std::string& name) const {
  auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

std::string ArgParser::pos(size_t i) const {
  return i < pos_values_.size() ? pos_values_[i] : std::string();
}

std::string ArgParser::help() const {
  std::ostringstream os;
  os << "usage: dtcl " << command_;
  for (const auto& p : positionals_)
    os << (p.required ? " " : " [") << p.name << (p.required ? "" : "]");
  os << " [options]\n\n" << summary_ << "\n";
  if (!positionals_.empty()) {
    os << "\narguments:\n";
    for (const auto& p : positionals_) {
      std::string left = "  " + p.name;
      left.resize(std::max<size_t>(left.size() + 2, 28), ' ');
      os << left << p.help << "\n";
    }
  }
  os << "\noptions:\n";
  for (const auto& s : specs_) {
    std::string left = "  " + s.name + (s.metavar.empty() ? "" : " " + s.metavar);
    left.resize(std::max<size_t>(left.size() + 2, 28), ' ');
    os << left << s.help;
    if (!s.default_value.empty()) os << " (default: " << s.default_value << ")";
    os << "\n";
  }
  return os.str();
}

void apply_common_options(const ArgParser& p) {
  if (p.has("--quiet")) log::set_level(log::Level::kWarn);
  if (p.has("--threads")) configure_threads(p.get_int("--threads"));
}

}  // namespace dtcl::cli
