// Model configuration (the `model:` section of a config file).
#pragma once

#include <string>

#include "core/config/schema.h"

namespace dtcl::models {

struct ModelConfig {
  int embed_dims = 256;
  int num_queries = 50;          ///< one-to-one instance queries
  int num_points_per_line = 20;  ///< point queries per instance
  int num_decoder_layers = 6;

  template <class V>
  void visit(V& v) {
    v("embed_dims", embed_dims, "channels of BEV and queries");
    v("num_queries", num_queries, "instance queries");
    v("num_points_per_line", num_points_per_line, "point queries per instance");
    v("num_decoder_layers", num_decoder_layers, "decoder layers");
  }
  void validate(const config::Key& k) const {
    config::require(embed_dims > 0, k / "embed_dims", "must be > 0, got ", embed_dims);
    config::require(num_queries > 0, k / "num_queries", "must be > 0, got ", num_queries);
    config::require(num_points_per_line >= 2, k / "num_points_per_line",
                    "must be >= 2, got ", num_points_per_line);
    config::require(num_decoder_layers >= 1, k / "num_decoder_layers",
                    "must be >= 1, got ", num_decoder_layers);
  }
};

}  // namespace dtcl::models
