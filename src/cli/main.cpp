// dtcl — the command-line entry point: dispatches to a subcommand and turns
// every error into "error: ..." and a non-zero exit code.
#include <c10/util/Exception.h>

#include <cstring>
#include <iostream>
#include <string>

#include "cli/commands.h"
#include "core/error.h"
#include "core/threads.h"

namespace {

void print_help() {
  std::cout << "usage: dtcl <command> [arguments] [options]\n\n"
               "DTCLMapper: online vectorised HD-map construction from surround cameras.\n\n"
               "commands:\n";
  for (const auto& c : dtcl::cli::commands()) {
    std::string name = std::string("  ") + c.name;
    name.resize(12, ' ');
    std::cout << name << c.summary << "\n";
  }
  std::cout << "\nRun 'dtcl <command> --help' for the options of a command.\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") ||
      !std::strcmp(argv[1], "help")) {
    print_help();
    return argc < 2 ? 1 : 0;
  }
  const std::string name = argv[1];
  dtcl::cli::Args args(argv + 2, argv + argc);
  for (const auto& c : dtcl::cli::commands()) {
    if (name != c.name) continue;
    try {
      dtcl::configure_threads(0);
      return c.run(args);
    } catch (const dtcl::Error& e) {
      std::cerr << "error: " << e.what() << "\n";
      return e.kind() == dtcl::ErrorKind::kUsage ? 2 : 1;
    } catch (const c10::Error& e) {
      std::cerr << "error: " << e.what_without_backtrace() << "\n";
      return 1;
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      return 1;
    }
  }
  std::cerr << "error: unknown command '" << name << "'; run 'dtcl --help'\n";
  return 2;
}
