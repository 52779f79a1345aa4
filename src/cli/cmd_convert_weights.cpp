#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/error.h"
#include "models/state_dict_io.h"
#include "train/converted_checkpoint.h"
#include "train/experiment_config.h"

namespace dtcl::cli {

int run_convert_weights(const Args& args) {
  ArgParser p("convert-weights",
              "Import a MapTR / MapTRv2 mmdet3d checkpoint (.pth) into a dtcl checkpoint of "
              "the network a config builds (tables: src/weights/maptr_weight_map.cpp).");
  p.positional("SRC",
               "the mmdet3d checkpoint (torch.save zip: {meta, state_dict} or a state dict)");
  p.option("--from", "maptr|maptrv2", "the source's parameter-name table");
  p.option("--config", "CONFIG",
           "config of the target network (e.g. configs/maptr_baseline_nusc.yaml)");
  p.option("--out", "CKPT", "dtcl checkpoint to write");
  p.multi("--allow-missing", "PATTERN",
          "accept unmapped source keys, shape mismatches and unfilled targets whose key matches "
          "this *-glob (repeatable); those targets keep their initial values");
  p.common_config_options();
  if (!p.parse(args)) return 0;
  apply_common_options(p);
  DTCL_CHECK(p.has("--from"), ErrorKind::kUsage, "--from",
             "give the source format: maptr or maptrv2");
  DTCL_CHECK(p.has("--config"), ErrorKind::kUsage, "--config", "give the target config");
  DTCL_CHECK(p.has("--out"), ErrorKind::kUsage, "--out", "give the checkpoint to write");
  const weights::SourceFormat format = weights::parse_source_format(p.get("--from"));
  std::string command_line = "dtcl convert-weights";
  for (const auto& a : args) command_line += " " + a;

  const auto rc = train::load_experiment(p.get("--config"), p.all("--set"));
  const auto source = models::read_state_dict(p.pos(0));
  auto model = models::build_model(rc.config.model, data::model_data_spec(rc.config.data));
  const weights::ConvertReport report = weights::convert_weights(
      source, format, rc.config.model, *model, p.all("--allow-missing"), p.pos(0));
  train::write_converted_checkpoint(p.get("--out"), model, rc, report, p.pos(0), format,
                                    command_line);
  for (const auto& w : report.waived) std::cout << "allowed: " << w << "\n";
  std::cout << "convert-weights: " << report.copied << " tensors copied, " << report.dropped.size()
            << " training-only source tensors dropped, " << report.waived.size()
            << " problems allowed; wrote " << p.get("--out") << "\n";
  return 0;
}

}  // namespace dtcl::cli
