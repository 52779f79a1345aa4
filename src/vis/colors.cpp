#include "vis/colors.h"

#include <cstddef>

namespace dtcl::vis {

std::array<unsigned char, 3> class_color(int label) {
  static const std::array<std::array<unsigned char, 3>, 6> palette = {{
      {0, 140, 255},   // divider: orange
      {255, 90, 30},   // ped_crossing: blue
      {40, 40, 230},   // boundary: red
      {60, 180, 60},   // green
      {200, 60, 200},  // magenta
      {30, 200, 200},  // yellow
  }};
  const int n = static_cast<int>(palette.size());
  return palette[static_cast<std::size_t>(((label % n) + n) % n)];
}

}  // namespace dtcl::vis
