#include "cli/args.h"
#include "cli/commands.h"

namespace dtcl::cli {

int run_inspect(const Args& args) {
  ArgParser p("inspect", "Print a Feather (Arrow IPC) file: schema, row count and first rows.");
  p.positional("FILE", "a .feather file");
  p.option("--rows", "N", "rows to print", "5");
  p.flag("--json", "write every column as JSON");
  if (!p.parse(args)) return 0;
  return not_available(p);
}

}  // namespace dtcl::cli
