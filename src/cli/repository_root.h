// The checkout the `dtcl` binary belongs to: the first folder holding
// configs/_base_, searched upwards from the binary's folder, then from the
// working directory. The demo and `dtcl synth` read the shipped configs there.
//
//   const std::string repo = cli::repository_root();   // "" when not found
#pragma once

#include <string>

namespace dtcl::cli {

std::string repository_root();

}  // namespace dtcl::cli
