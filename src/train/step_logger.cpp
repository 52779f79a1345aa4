#include "train/step_logger.h"

#include <algorithm>
#include <cstdio>

#include "core/log.h"

namespace dtcl::train {

std::string log_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4g", v);
  return buf;
}

StepLogger::StepLogger(const StepLoggerOptions& opts, const LrSchedule& schedule)
    : opts_(opts), schedule_(schedule), bar_("train", opts.total_iters - opts.start_iter) {
  if (opts_.is_main && opts_.write_files && !opts_.work_dir.empty()) {
    metrics_ = std::make_unique<MetricsWriter>(opts_.work_dir + "/metrics.jsonl");
    tb_ = std::make_unique<writers::TfEventsWriter>(opts_.work_dir + "/tb");
  }
}

void StepLogger::step(int64_t iter, const StepStats& s, bool last_step) {
  window_data_ += s.data_seconds;
  window_total_ += s.seconds;
  ++window_iters_;
  if (!opts_.is_main) return;
  progress(iter, s);
  if (iter % opts_.log_interval == 0 || last_step) record(iter, s);
}

void StepLogger::progress(int64_t iter, const StepStats& s) {
  std::string post = "loss " + log_number(s.total);
  for (size_t k = 0; k < s.term_names.size(); ++k) {
    post += " " + s.term_names[k] + " " + log_number(s.terms[k]);
  }
  post += " | data " +
          std::to_string(static_cast<int>(100 * s.data_seconds / std::max(s.seconds, 1e-9))) + "%";
  bar_.set_postfix(post);
  bar_.advance();
  if (!projected_ && iter - opts_.start_iter >= 3) {
    const double per_it = since_start_.seconds() / static_cast<double>(iter - opts_.start_iter);
    const int64_t left = opts_.total_iters - iter;
    log::info("projected wall time ", format_duration(per_it * static_cast<double>(left)),
              " for the remaining ", left, " iterations (", log_number(per_it),
              " s/it, evaluation excluded)");
    projected_ = true;
  }
}

void StepLogger::record(int64_t iter, const StepStats& s) {
  const double lr = opts_.base_lr * schedule_.factor(iter - 1);
  nlohmann::json rec = {{"kind", "train"},
                        {"iter", iter},
                        {"epoch", (iter - 1) / opts_.iters_per_epoch},
                        {"loss", s.total},
                        {"lr", lr},
                        {"grad_norm", s.grad_norm},
                        {"s_per_iter", window_total_ / static_cast<double>(window_iters_)},
                        {"data_share", window_total_ > 0 ? window_data_ / window_total_ : 0.0}};
  for (size_t k = 0; k < s.term_names.size(); ++k) rec[s.term_names[k]] = s.terms[k];
  if (metrics_) metrics_->write(rec);
  if (tb_) {
    tb_->add_scalar("train/loss", s.total, iter);
    tb_->add_scalar("train/lr", lr, iter);
    tb_->add_scalar("train/grad_norm", s.grad_norm, iter);
    for (size_t k = 0; k < s.term_names.size(); ++k) {
      tb_->add_scalar("train/" + s.term_names[k], s.terms[k], iter);
    }
  }
  window_data_ = window_total_ = 0;
  window_iters_ = 0;
}

void StepLogger::eval(const nlohmann::json& ev, int64_t iter) {
  if (!opts_.is_main) return;
  if (ev.contains("mAP") && ev["mAP"].is_number()) {
    const double m = ev["mAP"].get<double>();
    log::info("eval at iteration ", iter, ": mAP ", log_number(m));
    if (tb_) tb_->add_scalar("val/mAP", m, iter);
  }
  if (metrics_) {
    nlohmann::json rec = ev;
    rec["kind"] = "eval";
    metrics_->write(rec);
  }
}

}  // namespace dtcl::train
