#include "core/progress.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/log.h"

namespace dtcl {

std::string format_duration(double s) {
  char buf[64];
  if (s < 60) {
    std::snprintf(buf, sizeof(buf), "%.1fs", s);
  } else if (s < 3600) {
    std::snprintf(buf, sizeof(buf), "%dm%02ds", int(s) / 60, int(s) % 60);
  } else {
    std::snprintf(buf, sizeof(buf), "%dh%02dm", int(s) / 3600, (int(s) % 3600) / 60);
  }
  return buf;
}

Progress::Progress(std::string label, int64_t total, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {
  const char* env = std::getenv("DTCL_PROGRESS");
  interactive_ = log::verbose() && ((env && std::string(env) == "1") || isatty(STDERR_FILENO));
}

Progress::~Progress() {
  if (!finished_) finish();
}

double Progress::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::advance(int64_t n) {
  done_ += n;
  if (!interactive_) return;
  auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  if (now - last_draw_ < std::chrono::milliseconds(200)) return;
  last_draw_ = now;
  draw(false);
}

void Progress::set_postfix(const std::string& text) {
  std::lock_guard<std::mutex> lock(mutex_);
  postfix_ = text;
}

void Progress::draw(bool final) {
  const double el = elapsed_seconds();
  const int64_t d = done_.load();
  const double rate = el > 0 ? d / el : 0.0;
  std::string eta = "?";
  if (rate > 0 && total_ > 0) eta = format_duration((total_ - d) / rate);
  const int width = 24;
  const double frac = total_ > 0 ? double(d) / double(total_) : 0.0;
  const int filled = int(frac * width + 0.5);
  std::string bar(filled > width ? width : filled, '#');
  bar.resize(width, '.');
  std::fprintf(stderr, "\r%s [%s] %lld/%lld %.2f %s/s %s %s %s\x1b[K%s", label_.c_str(),
               bar.c_str(), (long long)d, (long long)total_, rate, unit_.c_str(),
               final ? "in" : "eta", final ? format_duration(el).c_str() : eta.c_str(),
               postfix_.c_str(), final ? "\n" : "");
  std::fflush(stderr);
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (interactive_) {
    draw(true);
  } else if (log::verbose()) {
    const double el = elapsed_seconds();
    log::info(label_, ": ", done_.load(), " ", unit_, " in ", format_duration(el), " (",
              el > 0 ? done_.load() / el : 0.0, " ", unit_, "/s) ", postfix_);
  }
}

}  // namespace dtcl
