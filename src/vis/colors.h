// The class colours every picture uses (BGR, OpenCV order), by class index:
// divider orange, ped_crossing blue, boundary red, then a fixed palette.
#pragma once

#include <array>

namespace dtcl::vis {

/// BGR colour of class `label` (cycles through a fixed palette).
std::array<unsigned char, 3> class_color(int label);

}  // namespace dtcl::vis
