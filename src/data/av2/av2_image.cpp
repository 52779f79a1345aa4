#include "data/av2/av2_image.h"

#include <algorithm>

#include "core/error.h"

namespace dtcl::data::av2 {

pipeline::ImageGeometry av2_image_geometry(int width, int height, const pipeline::ImageOptions& opt,
                                           int pad_size) {
  DTCL_CHECK(width <= pad_size && height <= pad_size, ErrorKind::kData, "data.av2.image_pad_size",
             "a ", width, "x", height, " image does not fit the ", pad_size, "-pixel square");
  pipeline::ImageGeometry g = pipeline::image_geometry(width, height, opt);
  const pipeline::ImageGeometry square = pipeline::image_geometry(pad_size, pad_size, opt);
  g.padded_w = std::max(g.padded_w, square.padded_w);
  g.padded_h = std::max(g.padded_h, square.padded_h);
  return g;
}

}  // namespace dtcl::data::av2
