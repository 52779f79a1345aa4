#include "data/nuscenes/can_bus_expansion.h"

#include <simdjson.h>

#include <algorithm>
#include <cctype>

#include "core/error.h"
#include "data/map/json_fields.h"

namespace dtcl::data::nusc {
namespace {

using simdjson::ondemand::json_type;
using simdjson::ondemand::value;

constexpr const char* kForm =
    "a JSON array of pose messages {\"utime\": int, \"pos\": [3], \"orientation\": [4], "
    "\"accel\": [3], \"rotation_rate\": [3], \"vel\": [3]}";

// The devkit's can_blacklist (nuscenes/can_bus/can_bus_api.py): scenes
// without CAN-bus data.
constexpr int kBlacklist[] = {161, 162, 163, 164, 165, 166, 167, 168, 170, 171, 172,
                              173, 174, 175, 176, 309, 310, 311, 312, 313, 314};

const char* kind(json_type t) {
  switch (t) {
    case json_type::array: return "an array";
    case json_type::object: return "an object";
    case json_type::number: return "a number";
    case json_type::string: return "a string";
    case json_type::boolean: return "a boolean";
    case json_type::null: return "null";
  }
  return "an unknown value";
}

class MessageReader {
 public:
  MessageReader(const std::string& where, size_t index) : where_(where), index_(index) {}

  [[noreturn]] void fail(std::string_view key, const std::string& what) const {
    DTCL_FAIL(ErrorKind::kData, where_, "message ", index_, ", key \"", key, "\": ", what);
  }

  json_type type(value& v, std::string_view key) const { return json::take(v.type(), where_, key); }

  int64_t utime(value v) const {
    const json_type t = type(v, "utime");
    if (t != json_type::number)
      fail("utime", std::string("expected an integer (µs), got ") + kind(t));
    simdjson::ondemand::number_type nt = json::take(v.get_number_type(), where_, "utime");
    if (nt == simdjson::ondemand::number_type::floating_point_number)
      fail("utime", "expected an integer (µs), got a floating-point number");
    if (nt == simdjson::ondemand::number_type::unsigned_integer)
      fail("utime", "expected an integer (µs) below 2^63");
    return json::take(v.get_int64(), where_, "utime");
  }

  template <size_t N>
  std::array<double, N> numbers(value v, std::string_view key) const {
    const std::string form = "expected an array of " + std::to_string(N) + " numbers";
    const json_type t = type(v, key);
    if (t != json_type::array) fail(key, form + ", got " + kind(t));
    std::array<double, N> out{};
    size_t n = 0;
    simdjson::ondemand::array arr = json::take(v.get_array(), where_, key);
    for (auto el : arr) {
      value x = json::take(std::move(el), where_, key);
      const json_type xt = type(x, key);
      if (xt != json_type::number)
        fail(key, form + ", got " + kind(xt) + " at [" + std::to_string(n) + "]");
      if (n < N) out[n] = json::take(x.get_double(), where_, key);
      ++n;
    }
    if (n != N) fail(key, form + ", got " + std::to_string(n));
    return out;
  }

 private:
  const std::string& where_;
  size_t index_;
};

}  // namespace

std::string can_pose_path(const std::string& can_bus_dir, const std::string& scene) {
  return can_bus_dir + "/" + scene + "_pose.json";
}

namespace {

std::vector<CanPoseMessage> parse_padded(const simdjson::padded_string& padded,
                                         const std::string& where) {
  simdjson::ondemand::parser parser;
  auto doc = json::take(parser.iterate(padded), where, "document");
  json_type top = json::take(doc.type(), where, "document");
  DTCL_CHECK(top == json_type::array, ErrorKind::kData, where, "expected ", kForm, ", got ",
             kind(top));
  simdjson::ondemand::array arr = json::take(doc.get_array(), where, "document");
  std::vector<CanPoseMessage> out;
  static constexpr std::string_view kSignals[3] = {"accel", "rotation_rate", "vel"};
  for (auto el : arr) {
    const size_t i = out.size();
    const MessageReader rd(where, i);
    value m = json::take(std::move(el), where, "message");
    const json_type mt = json::take(m.type(), where, "message");
    DTCL_CHECK(mt == json_type::object, ErrorKind::kData, where, "message ", i,
               ": expected an object {utime, pos, orientation, accel, rotation_rate, vel}, got ",
               kind(mt));
    simdjson::ondemand::object obj = json::take(m.get_object(), where, "message");
    CanPoseMessage msg;
    // utime, pos, orientation, then the three signals in the file's order.
    std::array<bool, 6> seen{};
    int next_signal = 0;
    for (auto field : obj) {
      std::string_view key = json::take(field.unescaped_key(), where, "key");
      value v = json::take(field.value(), where, key);
      int slot = -1;
      if (key == "utime") slot = 0;
      if (key == "pos") slot = 1;
      if (key == "orientation") slot = 2;
      for (int s = 0; s < 3; ++s)
        if (key == kSignals[s]) slot = 3 + s;
      if (slot < 0)
        rd.fail(key,
                "unexpected key (a pose message has exactly utime, pos, orientation, "
                "accel, rotation_rate, vel)");
      if (seen[static_cast<size_t>(slot)]) rd.fail(key, "duplicate key");
      seen[static_cast<size_t>(slot)] = true;
      if (slot == 0) {
        msg.utime = rd.utime(v);
      } else if (slot == 1) {
        rd.numbers<3>(v, key);
      } else if (slot == 2) {
        rd.numbers<4>(v, key);
      } else {
        msg.signal[static_cast<size_t>(slot - 3)] = rd.numbers<3>(v, key);
        msg.order[static_cast<size_t>(next_signal++)] = slot - 3;
      }
    }
    static constexpr std::string_view kNames[6] = {"utime", "pos",           "orientation",
                                                   "accel", "rotation_rate", "vel"};
    for (size_t s = 0; s < seen.size(); ++s)
      if (!seen[s]) rd.fail(kNames[s], "missing key");
    out.push_back(msg);
  }
  DTCL_CHECK(!out.empty(), ErrorKind::kData, where, "no pose messages (expected ", kForm,
             " with at least one message)");
  return out;
}

}  // namespace

std::vector<CanPoseMessage> parse_can_pose_messages(std::string_view text,
                                                    const std::string& where) {
  return parse_padded(simdjson::padded_string(text), where);
}

std::vector<CanPoseMessage> read_can_pose_messages(const std::string& path) {
  simdjson::padded_string text;
  DTCL_CHECK(!simdjson::padded_string::load(path).get(text), ErrorKind::kIo, path,
             "cannot read the CAN-bus pose file");
  return parse_padded(text, path);
}

CanSignals maptr_can_signals(const std::vector<CanPoseMessage>& msgs, int64_t timestamp_us) {
  DTCL_CHECK(!msgs.empty(), ErrorKind::kData, "can_bus", "no pose messages");
  // _get_can_bus_info: `last_pose` (chosen) and the loop variable `pose`
  // (scan end) of `for pose in pose_list: if pose['utime'] > ts: break;
  // last_pose = pose`.
  size_t chosen = 0, end = msgs.size() - 1;
  for (size_t i = 0; i < msgs.size(); ++i) {
    if (msgs[i].utime > timestamp_us) {
      end = i;
      break;
    }
    chosen = i;
  }
  CanSignals out{};
  for (size_t k = 0; k < 3; ++k) {
    const auto& v = msgs[end].signal[static_cast<size_t>(msgs[chosen].order[k])];
    for (size_t c = 0; c < 3; ++c) out[3 * k + c] = v[c];
  }
  return out;
}

bool can_bus_unavailable(const std::string& scene) {
  if (scene.size() != 10 || scene.compare(0, 6, "scene-") != 0) return true;
  for (size_t i = 6; i < 10; ++i)
    if (!std::isdigit(static_cast<unsigned char>(scene[i]))) return true;
  const int id = std::stoi(scene.substr(6));
  return std::find(std::begin(kBlacklist), std::end(kBlacklist), id) != std::end(kBlacklist);
}

}  // namespace dtcl::data::nusc
