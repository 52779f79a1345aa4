#include <gtest/gtest.h>

#include <sys/mman.h>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "core/allocator.h"
#include "core/error.h"
#include "core/geometry/polyline.h"
#include "core/geometry/pose.h"
#include "core/hash.h"
#include "core/huge_pages.h"
#include "core/io/atomic_file.h"
#include "core/metrics_writer.h"
#include "core/str_format.h"
#include "core/threads.h"
#include "test_paths.h"

namespace dtcl {
namespace {

TEST(Error, CarriesKindWhereAndMessage) {
  const Error e(ErrorKind::kData, "scene.json", "missing token abc");
  EXPECT_EQ(std::string(e.what()), "scene.json: missing token abc");
  EXPECT_EQ(e.where(), "scene.json");
  EXPECT_EQ(e.kind(), ErrorKind::kData);
  DTCL_EXPECT_THROW_WITH(DTCL_CHECK(1 == 2, ErrorKind::kConfig, "a.b", "got ", 3), "a.b: got 3");
}

TEST(StrFormat, PrintsLikePrintfAtAnyLength) {
  EXPECT_EQ(dtcl::str_format("%08x", 0xbeefu), "0000beef");
  EXPECT_EQ(dtcl::str_format("%-*s|%9.4f", 6, "ab", 0.5), "ab    |   0.5000");
  EXPECT_EQ(dtcl::str_format("%s", ""), "");
  // Longer than the stack buffer: the second pass writes all of it.
  const std::string long_text(1000, 'x');
  EXPECT_EQ(dtcl::str_format("<%s>", long_text.c_str()), "<" + long_text + ">");
}

TEST(Hash, IsFnv1a64) {
  // FNV-1a 64 reference values.
  EXPECT_EQ(hash_hex(""), "cbf29ce484222325");
  EXPECT_EQ(hash_hex("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(hash_hex("foobar"), "85944171f73967e8");
}

TEST(AtomicFile, WritesAndKeepsPreviousFileWhenWriterFails) {
  const std::string dir = test::make_temp_dir("atomic");
  const std::string p = dir + "/out.txt";
  io::write_file_atomic(p, "first");
  EXPECT_EQ(io::read_file(p), "first");
  EXPECT_THROW(io::write_atomic(p,
                                [](const std::string& tmp) {
                                  std::ofstream(tmp) << "partial";
                                  throw std::runtime_error("killed");
                                }),
               std::runtime_error);
  EXPECT_EQ(io::read_file(p), "first");
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename(), "out.txt");  // no temp file left behind
  }
  DTCL_EXPECT_THROW_CONTAINS(io::write_file_atomic(dir + "/no/such/dir/x", "y"),
                             "directory does not exist");
}

TEST(MetricsWriter, AppendsOneJsonObjectPerLine) {
  const std::string p = test::make_temp_dir("metrics") + "/metrics.jsonl";
  {
    MetricsWriter w(p);
    w.write({{"iter", 1}, {"loss", 2.5}});
    w.write({{"iter", 2}, {"loss", 1.5}});
  }
  const auto recs = read_metrics(p);
  ASSERT_EQ(recs.size(), 2u);
  EXPECT_EQ(recs[1]["iter"], 2);
  EXPECT_DOUBLE_EQ(recs[0]["loss"].get<double>(), 2.5);
}

TEST(Pose3, ComposesAndInverts) {
  // 90 degrees about z, then translate (1, 2, 3).
  const double h = std::sqrt(0.5);
  const Pose3 a2b = Pose3::from_wxyz({h, 0, 0, h}, {1, 2, 3});
  const Eigen::Vector3d p = a2b * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR(p.x(), 1.0, 1e-12);
  EXPECT_NEAR(p.y(), 3.0, 1e-12);
  EXPECT_NEAR(p.z(), 3.0, 1e-12);
  const Eigen::Vector3d back = a2b.inverse() * p;
  EXPECT_NEAR(back.x(), 1.0, 1e-12);
  EXPECT_NEAR(a2b.yaw(), M_PI / 2, 1e-12);
  const Pose2 se2 = Pose2::from_pose3(a2b);
  const Eigen::Vector2d q = se2 * Eigen::Vector2d(1, 0);
  EXPECT_NEAR(q.x(), 1.0, 1e-12);
  EXPECT_NEAR(q.y(), 3.0, 1e-12);
  const Eigen::Vector2d r = (se2.inverse() * se2) * Eigen::Vector2d(4, 5);
  EXPECT_NEAR(r.x(), 4.0, 1e-12);
  EXPECT_NEAR(r.y(), 5.0, 1e-12);
}

TEST(Pose3, RejectsZeroAndNanQuaternions) {
  DTCL_EXPECT_THROW_CONTAINS(Pose3::from_wxyz({0, 0, 0, 0}, {0, 0, 0}, "tok1"),
                             "tok1: invalid rotation quaternion");
  DTCL_EXPECT_THROW_CONTAINS(Pose3::from_wxyz({NAN, 0, 0, 1}, {0, 0, 0}, "tok2"),
                             "tok2: invalid rotation quaternion");
}

TEST(Polyline, ResamplesByArcLengthLikeShapely) {
  // An L of length 4: (0,0)->(2,0)->(2,2). 5 points at 0,1,2,3,4.
  const Polyline l{{0, 0}, {2, 0}, {2, 2}};
  const Polyline r = resample_by_arc_length(l, 5);
  const Polyline expect{{0, 0}, {1, 0}, {2, 0}, {2, 1}, {2, 2}};
  ASSERT_EQ(r.size(), 5u);
  for (size_t i = 0; i < r.size(); ++i) {
    EXPECT_DOUBLE_EQ(r[i].x, expect[i].x) << i;
    EXPECT_DOUBLE_EQ(r[i].y, expect[i].y) << i;
  }
  // A closed ring stays exactly closed.
  const Polyline ring{{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0}};
  const Polyline rr = resample_by_arc_length(ring, 7);
  EXPECT_EQ(rr.front(), rr.back());
  EXPECT_TRUE(is_closed(ring));
  EXPECT_FALSE(is_closed(l));
  // Degenerate input: a single point repeats.
  const Polyline one = resample_by_arc_length({{3, 4}}, 3);
  EXPECT_EQ(one, (Polyline{{3, 4}, {3, 4}, {3, 4}}));
  EXPECT_DOUBLE_EQ(polyline_length(l), 4.0);
}

// The kB of AnonHugePages of the mapping that starts at `begin` in
// /proc/self/smaps (-1 if not found).
long anon_huge_kb(uintptr_t begin) {
  std::ifstream in("/proc/self/smaps");
  std::string line;
  bool in_map = false;
  while (std::getline(in, line)) {
    unsigned long lo = 0, hi = 0;
    if (std::sscanf(line.c_str(), "%lx-%lx ", &lo, &hi) == 2 && line.find(':') > line.find('-')) {
      in_map = lo == begin;
      continue;
    }
    if (in_map && line.rfind("AnonHugePages:", 0) == 0) {
      std::istringstream ss(line.substr(14));
      long kb = -1;
      ss >> kb;
      return kb;
    }
  }
  return -1;
}

TEST(HugePages, AdvisedRegionIsBackedByHugePages) {
  std::ifstream thp("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string mode((std::istreambuf_iterator<char>(thp)), std::istreambuf_iterator<char>());
  if (mode.find("[never]") != std::string::npos || mode.empty())
    GTEST_SKIP() << "transparent huge pages are off: " << mode;
  // A 2 MiB-aligned 8 MiB anonymous mapping inside a 10 MiB one.
  const size_t mib = size_t{1} << 20;
  void* raw = mmap(nullptr, 10 * mib, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(raw, MAP_FAILED);
  const uintptr_t aligned = (reinterpret_cast<uintptr_t>(raw) + 2 * mib - 1) & ~(2 * mib - 1);
  char* p = reinterpret_cast<char*>(aligned);
  advise_huge_pages(p, 8 * mib);  // splits the mapping at the advised range
  for (size_t i = 0; i < 8 * mib; i += 4096) p[i] = static_cast<char>(i);
  EXPECT_GT(anon_huge_kb(aligned), 0);
  EXPECT_EQ(p[4096], static_cast<char>(4096));
  // Unaligned, tiny and null ranges are ignored without touching memory.
  advise_huge_pages(p + 1, 100);
  advise_huge_pages(nullptr, 8 * mib);
  munmap(raw, 10 * mib);
}

}  // namespace
}  // namespace dtcl

// The allocator CMake linked is the one the process runs on, and the start-up
// line names it. A big block freed and taken again comes back from the
// allocator's cache (tcmalloc) instead of a fresh mmap.
// retain_freed_memory reaches tcmalloc's release-rate setting where tcmalloc
// is linked (the weak symbol resolves), and says so; elsewhere it does nothing.
TEST(Allocator, RetainFreedMemoryReachesTcmalloc) {
  const bool tcmalloc = std::string(DTCL_LINKED_ALLOCATOR) == "tcmalloc_minimal";
  EXPECT_EQ(dtcl::retain_freed_memory(), tcmalloc);
}

TEST(Allocator, LinkedAllocatorIsActiveAndReported) {
  EXPECT_EQ(dtcl::loaded_allocator(), DTCL_LINKED_ALLOCATOR);
  EXPECT_NE(dtcl::runtime_summary().find(std::string("allocator: ") + DTCL_LINKED_ALLOCATOR),
            std::string::npos);
  if (std::string(DTCL_LINKED_ALLOCATOR) != "tcmalloc_minimal")
    GTEST_SKIP() << "system malloc build";
  constexpr size_t kBytes = size_t{64} << 20;
  void* a = std::malloc(kBytes);
  ASSERT_NE(a, nullptr);
  std::free(a);
  void* b = std::malloc(kBytes);
  EXPECT_EQ(a, b) << "tcmalloc should reuse the freed 64 MiB span";
  std::free(b);
}
