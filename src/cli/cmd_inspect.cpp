#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "data/av2/feather_inspect.h"

namespace dtcl::cli {

int run_inspect(const Args& args) {
  ArgParser p("inspect", "Print a Feather (Arrow IPC) file: schema, row count and first rows.");
  p.positional("FILE", "a .feather file");
  p.option("--rows", "N", "rows to print", "5");
  p.flag("--json", "write every column as JSON");
  if (!p.parse(args)) return 0;
  const std::string path = p.pos(0);
  const data::feather::FeatherTable t = data::feather::read_feather(path);
  if (p.has("--json")) {
    data::feather::print_feather_json(t, path, std::cout);
  } else {
    data::feather::print_feather_summary(t, path, p.get_int("--rows"), std::cout);
  }
  return 0;
}

}  // namespace dtcl::cli
