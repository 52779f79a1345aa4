// The TensorBoard record format against hand-derived bytes, and a writer /
// reader round trip.
#include <gtest/gtest.h>

#include <string>

#include "test_paths.h"
#include "writers/tfevents.h"

namespace dtcl::writers {
namespace {

TEST(TfEvents, Crc32cKnownVector) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32c(s.data(), s.size()), 0xE3069283u);
  const uint32_t c = 0xE3069283u;
  EXPECT_EQ(masked_crc32c(s.data(), s.size()), ((c >> 15) | (c << 17)) + 0xa282ead8u);
}

TEST(TfEvents, ScalarEventBytes) {
  const std::string ev = encode_scalar_event(0.0, 1, "a", 1.0f);
  // Event{1: double 0, 2: varint 1, 5: Summary{1: Value{1: "a", 2: float 1}}}
  const unsigned char expected[] = {0x09, 0,    0,    0,    0,    0,    0,    0,
                                    0,    0x10, 0x01, 0x2a, 0x0a, 0x0a, 0x08, 0x0a,
                                    0x01, 'a',  0x15, 0x00, 0x00, 0x80, 0x3f};
  ASSERT_EQ(ev.size(), sizeof(expected));
  for (size_t i = 0; i < ev.size(); ++i) {
    EXPECT_EQ(static_cast<unsigned char>(ev[i]), expected[i]) << "byte " << i;
  }
  const std::string rec = frame_record(ev);
  ASSERT_EQ(rec.size(), 8 + 4 + ev.size() + 4);
  EXPECT_EQ(static_cast<unsigned char>(rec[0]), ev.size());
}

TEST(TfEvents, WriterRoundTrip) {
  const std::string dir = test::make_temp_dir("tfevents");
  std::string path;
  {
    TfEventsWriter w(dir);
    w.add_scalar("train/loss", 2.5, 10);
    w.add_scalar("train/lr", 1e-4, 10);
    w.add_scalar("train/loss", 1.25, 20);
    path = w.path();
  }
  EXPECT_NE(path.find("/events.out.tfevents."), std::string::npos);
  const auto s = read_tfevents_scalars(path);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].tag, "train/loss");
  EXPECT_EQ(s[0].step, 10);
  EXPECT_FLOAT_EQ(s[0].value, 2.5f);
  EXPECT_FLOAT_EQ(s[1].value, 1e-4f);
  EXPECT_EQ(s[2].step, 20);
  EXPECT_FLOAT_EQ(s[2].value, 1.25f);
}

}  // namespace
}  // namespace dtcl::writers
