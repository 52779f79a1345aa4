#include "train/converted_checkpoint.h"

#include "train/checkpoint.h"
#include "train/optimizer.h"

namespace dtcl::train {

void write_converted_checkpoint(const std::string& path, models::DTCLMapper& model,
                                const ResolvedConfig& rc, const weights::ConvertReport& report,
                                const std::string& source_path, weights::SourceFormat format,
                                const std::string& command_line) {
  CheckpointMeta meta;
  meta.config_yaml = rc.yaml;
  meta.config_hash = rc.hash;
  meta.command_line = command_line;
  meta.extra = {{"converted_from",
                 {{"path", source_path},
                  {"format", weights::source_format_name(format)},
                  {"copied", report.copied},
                  {"dropped", report.dropped},
                  {"waived", report.waived}}}};
  const auto& opt_cfg = rc.config.train.optimizer;
  auto groups = make_param_groups(*model, opt_cfg, opt_cfg.lr);
  auto opt = build_adamw(groups, opt_cfg);
  save_checkpoint(path, *model, opt.get(), meta);
}

}  // namespace dtcl::train
