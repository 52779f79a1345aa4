// Faults end a `dtcl train` run cleanly, on a small synthetic world:
// SIGTERM / SIGINT save a checkpoint and exit 143 / 130, and --resume auto
// continues from it; a killed worker stops the other one (launcher, and
// torchrun's environment without a launcher, where the survivor names the
// dead rank within train.dist_timeout_s); a checkpoint write cut short by a
// file-size limit (a full disk) is an error naming the path and the previous
// checkpoint is what --resume auto picks; an image removed mid-run stops the
// run naming it, or is skipped with a warning under data.skip_bad_samples.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/io/atomic_file.h"
#include "run_dtcl.h"
#include "test_paths.h"
#include "train/checkpoint.h"
#include "train/launcher.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using dtcl::test::run_dtcl;

bool has(const std::string& out, const std::string& s) { return out.find(s) != std::string::npos; }

/// A 2-scene world (1 train + 1 val scene of 3 frames).
std::string world() { return dtcl::test::tiny_cli_world("cli_faults_world"); }

/// `dtcl train` on `data` (default world()) in `work` with quick settings:
/// one sample per step, no evaluation, a metrics line and a checkpoint
/// after every step.
std::string train_args(const std::string& work, const std::string& extra,
                       const std::string& data = world()) {
  return "train " + data + "/config.yaml --work-dir " + work +
         " --set data.batch_size=1 --set train.eval_interval=0 --set train.log_interval=1"
         " --set train.checkpoint.interval_iters=1 " +
         extra;
}

/// A dtcl process started in the background, its output in a log file.
struct Proc {
  pid_t pid = -1;
  std::string log;
  int code = -1;  ///< exit code, 128 + signal if killed; -1 while running

  std::string output() const {
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  /// Waits until the log contains `text` (true) or the process ends or
  /// `seconds` pass (false).
  bool wait_for(const std::string& text, double seconds) {
    const auto until = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < until) {
      if (has(output(), text)) return true;
      if (poll()) return has(output(), text);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }
  /// Waits until the first step of a run in `work` is logged to its
  /// metrics.jsonl (the signal handlers are installed by then).
  bool wait_first_step(const std::string& work, double seconds) {
    const auto until = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < until && !poll()) {
      std::error_code ec;
      if (fs::file_size(work + "/metrics.jsonl", ec) > 0 && !ec) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }
  /// True once exited (code set).
  bool poll() {
    if (code >= 0) return true;
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) != pid) return false;
    code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return true;
  }
  /// Waits up to `seconds` for the exit; kills it (and fails) after that.
  /// Returns the seconds waited.
  double wait_exit(double seconds) {
    const auto start = Clock::now();
    while (!poll()) {
      if (Clock::now() - start > std::chrono::duration<double>(seconds)) {
        ::kill(pid, SIGKILL);
        ADD_FAILURE() << "dtcl did not exit within " << seconds << " s:\n" << output();
        ::waitpid(pid, nullptr, 0);
        code = 137;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return std::chrono::duration<double>(Clock::now() - start).count();
  }
};

/// Starts `dtcl <args>` with `env` ("KEY=VALUE") added and, if
/// `fsize_limit` > 0, RLIMIT_FSIZE set to it.
Proc spawn(const std::string& args, const std::string& log,
           const std::vector<std::string>& env = {}, rlim_t fsize_limit = 0) {
  std::vector<std::string> argv{"dtcl"};
  std::istringstream in(args);
  for (std::string a; in >> a;) argv.push_back(a);
  Proc p;
  p.log = log;
  p.pid = ::fork();
  if (p.pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    for (const auto& e : env) ::putenv(const_cast<char*>(e.c_str()));
    if (fsize_limit > 0) {
      struct rlimit rl {
        fsize_limit, fsize_limit
      };
      ::setrlimit(RLIMIT_FSIZE, &rl);
    }
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    const std::string bin = std::string(DTCL_BINARY_DIR) + "/bin/dtcl";
    ::execv(bin.c_str(), cargv.data());
    ::_exit(127);
  }
  return p;
}

/// The iteration of "stopped by signal S at iteration N".
int stopped_at(const std::string& out) {
  std::smatch m;
  const std::regex re("stopped by signal [0-9]+ at iteration ([0-9]+)");
  return std::regex_search(out, m, re) ? std::stoi(m[1]) : -1;
}

std::string ckpt(const std::string& work, int iter) {
  char name[64];
  std::snprintf(name, sizeof(name), "/checkpoints/iter_%09d.ckpt", iter);
  return work + name;
}

void expect_stop_by_signal(int sig, int want_code) {
  const std::string work = dtcl::test::make_temp_dir("cli_faults_sig");
  Proc p = spawn(train_args(work, "--set train.max_iters=100000"), work + "/log.txt");
  ASSERT_TRUE(p.wait_first_step(work, 120)) << p.output();
  ::kill(p.pid, sig);
  p.wait_exit(60);
  const std::string out = p.output();
  EXPECT_EQ(p.code, want_code) << out;
  const int iter = stopped_at(out);
  ASSERT_GE(iter, 1) << out;
  EXPECT_TRUE(has(out, "stopped by signal " + std::to_string(sig) + " at iteration " +
                           std::to_string(iter) + "; checkpoint " + ckpt(work, iter) +
                           "; continue with --resume auto"))
      << out;
  EXPECT_TRUE(has(out, "(interrupted)")) << out;
  ASSERT_TRUE(fs::exists(ckpt(work, iter))) << out;
  EXPECT_EQ(dtcl::train::read_checkpoint_meta(ckpt(work, iter)).iter, iter);
  if (sig != SIGTERM) return;
  // max_iters counts the run's steps: one more than the checkpoint's.
  const auto r =
      run_dtcl(train_args(work, "--resume auto --set train.max_iters=" + std::to_string(iter + 1)));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(
      has(r.output, "resumed from " + ckpt(work, iter) + " at iteration " + std::to_string(iter)))
      << r.output;
  EXPECT_TRUE(
      has(r.output, "train: steps " + std::to_string(iter) + " -> " + std::to_string(iter + 1)))
      << r.output;
}

TEST(FaultsCli, SigtermSavesExits143AndResumeAutoContinues) { expect_stop_by_signal(SIGTERM, 143); }

TEST(FaultsCli, SigintSavesAndExits130) { expect_stop_by_signal(SIGINT, 130); }

TEST(FaultsCli, ResumeAutoSkipsADamagedNewestCheckpoint) {
  const std::string work = dtcl::test::make_temp_dir("cli_faults_damaged");
  const auto first = run_dtcl(train_args(work, "--set train.max_iters=2"));
  ASSERT_EQ(first.code, 0) << first.output;
  ASSERT_TRUE(fs::exists(ckpt(work, 1)) && fs::exists(ckpt(work, 2))) << first.output;
  // Four bytes flipped in the middle of the newest checkpoint.
  std::string bytes = dtcl::io::read_file(ckpt(work, 2));
  for (size_t k = 0; k < 4; ++k)
    bytes[bytes.size() / 2 + k] = static_cast<char>(~bytes[bytes.size() / 2 + k]);
  dtcl::io::write_file_atomic(ckpt(work, 2), bytes);
  const auto direct =
      run_dtcl(train_args(work, "--resume " + ckpt(work, 2) + " --set train.max_iters=1"));
  EXPECT_NE(direct.code, 0) << direct.output;
  EXPECT_TRUE(has(direct.output, ckpt(work, 2) + ": damaged checkpoint: entry '")) << direct.output;
  // max_iters counts the run's steps: checkpoint 1, then step 2.
  const auto r = run_dtcl(train_args(work, "--resume auto --set train.max_iters=2"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(
      has(r.output, "resume auto: skipping damaged checkpoint " + ckpt(work, 2) + ": entry '"))
      << r.output;
  EXPECT_TRUE(has(r.output, "resume auto: falling back to " + ckpt(work, 1))) << r.output;
  EXPECT_TRUE(has(r.output, "resumed from " + ckpt(work, 1) + " at iteration 1")) << r.output;
}

TEST(FaultsCli, LauncherStopsTheOtherWorkerWhenOneIsKilled) {
  const std::string work = dtcl::test::make_temp_dir("cli_faults_launcher");
  Proc p = spawn(train_args(work, "--nproc 2 --set train.max_iters=100000"), work + "/log.txt");
  ASSERT_TRUE(p.wait_first_step(work, 120)) << p.output();
  // The launcher's children are the workers; kill the one with RANK=1.
  pid_t victim = -1;
  std::ifstream children("/proc/" + std::to_string(p.pid) + "/task/" + std::to_string(p.pid) +
                         "/children");
  for (pid_t c; children >> c;) {
    const std::string env =
        std::string(1, '\0') + dtcl::io::read_file("/proc/" + std::to_string(c) + "/environ");
    if (has(env, std::string("\0RANK=1\0", 8))) victim = c;
  }
  ASSERT_GT(victim, 0) << p.output();
  ::kill(victim, SIGKILL);
  const double secs = p.wait_exit(40);
  const std::string out = p.output();
  EXPECT_EQ(p.code, 137) << out;
  EXPECT_TRUE(has(out, "worker 1 exited with code 137; stopping the other workers")) << out;
  EXPECT_LT(secs, 35.0) << out;
  std::printf("the launcher exited %.1f s after worker 1 was killed\n", secs);
}

TEST(FaultsCli, UnderTorchrunsEnvironmentADeadRankEndsTheOtherNamingIt) {
  const std::string work = dtcl::test::make_temp_dir("cli_faults_torchrun");
  const int port = dtcl::train::find_free_port();
  const int timeout_s = 20;
  const std::string args = train_args(
      work, "--set train.max_iters=100000 --set train.dist_timeout_s=" + std::to_string(timeout_s));
  auto env = [&](int rank) {
    return std::vector<std::string>{"RANK=" + std::to_string(rank),
                                    "LOCAL_RANK=" + std::to_string(rank), "WORLD_SIZE=2",
                                    "MASTER_ADDR=127.0.0.1", "MASTER_PORT=" + std::to_string(port)};
  };
  Proc r0 = spawn(args, work + "/rank0.txt", env(0));
  Proc r1 = spawn(args, work + "/rank1.txt", env(1));
  ASSERT_TRUE(r0.wait_first_step(work, 120)) << r0.output() << "\n--- rank 1:\n" << r1.output();
  ::kill(r1.pid, SIGKILL);
  r1.wait_exit(10);
  const double secs = r0.wait_exit(timeout_s + 20);
  const std::string out = r0.output();
  EXPECT_NE(r0.code, 0) << out;
  EXPECT_LT(r0.code, 128) << "rank 0 must exit with an error, not be killed:\n" << out;
  EXPECT_TRUE(has(out, "failed on rank 0 of 2: rank 1 stopped responding")) << out;
  EXPECT_LT(secs, static_cast<double>(timeout_s)) << out;
  std::printf("rank 0 exited %.1f s after rank 1 was killed (dist_timeout_s %d)\n", secs,
              timeout_s);
}

TEST(FaultsCli, CheckpointWriteCutShortIsAnErrorAndThePreviousOneIsResumed) {
  const std::string work = dtcl::test::make_temp_dir("cli_faults_full");
  const auto first = run_dtcl(train_args(work, "--set train.max_iters=1"));
  ASSERT_EQ(first.code, 0) << first.output;
  const std::string good = ckpt(work, 1);
  ASSERT_TRUE(fs::exists(good)) << first.output;
  const auto size = fs::file_size(good);
  const std::string before = dtcl::io::read_file(good);
  // A file-size limit of half a checkpoint: the next checkpoint cannot be
  // written, as on a full disk.
  Proc p = spawn(train_args(work, "--resume auto --set train.max_iters=2"), work + "/log.txt", {},
                 static_cast<rlim_t>(size / 2));
  p.wait_exit(120);
  const std::string out = p.output();
  EXPECT_NE(p.code, 0) << out;
  EXPECT_LT(p.code, 128) << "an error, not a signal (SIGXFSZ):\n" << out;
  EXPECT_TRUE(has(out, ckpt(work, 2) + ": ")) << out;
  EXPECT_TRUE(has(out, "disk full")) << out;
  EXPECT_FALSE(fs::exists(ckpt(work, 2)));
  EXPECT_EQ(dtcl::io::read_file(good), before);
  const auto again = run_dtcl(train_args(work, "--resume auto --set train.max_iters=2"));
  EXPECT_EQ(again.code, 0) << again.output;
  EXPECT_TRUE(has(again.output, "resumed from " + good + " at iteration 1")) << again.output;
}

/// The CAM_FRONT image of the last frame of every scene (no later frame
/// has it as history).
std::vector<std::string> last_frame_images(const std::string& data) {
  std::map<std::string, std::string> last;  // scene prefix -> newest file
  for (const auto& e : fs::directory_iterator(data + "/samples/CAM_FRONT")) {
    const std::string f = e.path().string();
    const std::string scene =
        e.path().filename().string().substr(0, e.path().filename().string().find("__"));
    if (last[scene] < f) last[scene] = f;
  }
  std::vector<std::string> out;
  for (const auto& [s, f] : last) out.push_back(f);
  return out;
}

void remove_images_mid_run(bool skip) {
  // A world of its own: its files are removed.
  const std::string data = dtcl::test::make_temp_dir("cli_faults_data");
  fs::copy(world(), data, fs::copy_options::recursive);
  std::string cfg = dtcl::io::read_file(data + "/config.yaml");
  cfg = std::regex_replace(cfg, std::regex(world()), data);
  dtcl::io::write_file_atomic(data + "/config.yaml", cfg);
  const std::string work = dtcl::test::make_temp_dir("cli_faults_rm");
  Proc p = spawn(train_args(work,
                            std::string("--set train.max_iters=100000") +
                                (skip ? " --set data.skip_bad_samples=true" : ""),
                            data),
                 work + "/log.txt");
  ASSERT_TRUE(p.wait_first_step(work, 120)) << p.output();
  const auto images = last_frame_images(data);
  ASSERT_FALSE(images.empty());
  for (const auto& f : images) fs::remove(f);
  // One sample per step: the removed one is due within an epoch (3 steps).
  if (!skip) {
    p.wait_exit(120);
    const std::string out = p.output();
    EXPECT_NE(p.code, 0) << out;
    EXPECT_LT(p.code, 128) << out;
    bool named = false;
    for (const auto& f : images) named = named || has(out, f + ": image file not found");
    EXPECT_TRUE(named) << out;
    EXPECT_TRUE(has(out, "set data.skip_bad_samples: true to skip such samples")) << out;
    return;
  }
  ASSERT_TRUE(p.wait_for("data.skip_bad_samples: skipping sample ", 120)) << p.output();
  EXPECT_TRUE(p.wait_for("image file not found); using sample ", 5)) << p.output();
  // It keeps training: stop it and see it save.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  ::kill(p.pid, SIGTERM);
  p.wait_exit(60);
  EXPECT_EQ(p.code, 143) << p.output();
}

TEST(FaultsCli, AnImageRemovedMidRunStopsTheRunNamingIt) { remove_images_mid_run(false); }

TEST(FaultsCli, AnImageRemovedMidRunIsSkippedUnderSkipBadSamples) { remove_images_mid_run(true); }

}  // namespace
