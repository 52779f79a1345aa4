// The dtcl subcommands. Each lives in its own cmd_<name>.cpp and receives the
// arguments after its name; it returns the process exit code.
#pragma once

#include <string>
#include <vector>

namespace dtcl::cli {

class ArgParser;

using Args = std::vector<std::string>;

struct Command {
  const char* name;
  const char* summary;
  int (*run)(const Args& args);
};

/// Every subcommand, in the order `dtcl --help` lists them.
const std::vector<Command>& commands();

/// Exit code 2 and a message for a subcommand this build does not provide yet.
int not_available(const ArgParser& parser);

int run_config(const Args& args);
int run_synth(const Args& args);
int run_prepare(const Args& args);
int run_gt(const Args& args);
int run_inspect(const Args& args);
int run_train(const Args& args);
int run_eval(const Args& args);
int run_infer(const Args& args);
int run_vis(const Args& args);
int run_bench(const Args& args);
int run_ablate(const Args& args);
int run_plot(const Args& args);
int run_demo(const Args& args);
int run_convert_weights(const Args& args);
int run_convert_results(const Args& args);

}  // namespace dtcl::cli
