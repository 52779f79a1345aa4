#include "eval/submission_vector.h"

#include <simdjson.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <unordered_map>

#include "core/error.h"
#include "core/io/atomic_file.h"

namespace dtcl::eval {
namespace {

using simdjson::dom::array;
using simdjson::dom::element;
using simdjson::dom::object;

void append_double(std::string& out, double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  std::string_view s(buf, static_cast<size_t>(r.ptr - buf));
  out.append(s);
  if (s.find_first_of(".en") == std::string_view::npos) out.append(".0");
}

// ours → theirs: (x, y) → (y, -x); theirs → ours: (x, y) → (-y, x).
Point2 to_theirs(const Point2& p, bool turn) { return turn ? Point2{p.y, -p.x} : p; }
Point2 to_ours(const Point2& p, bool turn) { return turn ? Point2{-p.y, p.x} : p; }

}  // namespace

const std::vector<std::string>& submission_class_names() {
  static const std::vector<std::string> names{"ped_crossing", "divider", "boundary"};
  return names;
}

bool turns_to_ego_axes(const std::array<double, 4>& range) {
  return (range[3] - range[1]) > (range[2] - range[0]);
}

ResultsFile read_submission_vector(const std::string& path,
                                   const std::vector<std::string>& class_names,
                                   const std::array<double, 4>& range) {
  const bool turn = turns_to_ego_axes(range);
  std::vector<int> label_map;  // their id → our label or -1
  for (const std::string& n : submission_class_names()) {
    auto it = std::find(class_names.begin(), class_names.end(), n);
    label_map.push_back(it == class_names.end() ? -1 : static_cast<int>(it - class_names.begin()));
  }
  simdjson::dom::parser parser;
  simdjson::padded_string text;
  DTCL_CHECK(simdjson::padded_string::load(path).get(text) == simdjson::SUCCESS, ErrorKind::kIo,
             path, "cannot read the file");
  element doc;
  const auto err = parser.parse(text).get(doc);
  DTCL_CHECK(err == simdjson::SUCCESS, ErrorKind::kData, path,
             "invalid JSON: ", simdjson::error_message(err));
  auto fail = [&](const std::string& what) { DTCL_FAIL(ErrorKind::kData, path, what); };
  object root;
  if (doc.get_object().get(root) != simdjson::SUCCESS) fail("the file is not an object");
  ResultsFile out;
  element meta;
  if (root["meta"].get(meta) == simdjson::SUCCESS) {
    out.meta = nlohmann::json::parse(simdjson::to_string(meta));
  }
  object results;
  if (root["results"].get_object().get(results) != simdjson::SUCCESS) {
    fail("no \"results\" object keyed by sample token (not a submission_vector.json)");
  }
  bool any_ids = false;
  for (auto field : results) {
    const std::string token(field.key);
    const std::string where = "sample " + token;
    object s;
    if (field.value.get_object().get(s) != simdjson::SUCCESS) fail(where + " is not an object");
    array vectors, scores, labels;
    if (s["vectors"].get_array().get(vectors) != simdjson::SUCCESS)
      fail(where + " has no \"vectors\" list");
    if (s["scores"].get_array().get(scores) != simdjson::SUCCESS)
      fail(where + " has no \"scores\" list");
    if (s["labels"].get_array().get(labels) != simdjson::SUCCESS)
      fail(where + " has no \"labels\" list");
    array ids;
    const bool has_ids = s["global_ids"].get_array().get(ids) == simdjson::SUCCESS;
    DTCL_CHECK(vectors.size() == scores.size() && vectors.size() == labels.size() &&
                   (!has_ids || ids.size() == vectors.size()),
               ErrorKind::kData, path, where, ": \"vectors\", \"scores\", \"labels\"",
               has_ids ? ", \"global_ids\"" : "", " differ in length (", vectors.size(), ", ",
               scores.size(), ", ", labels.size(), ")");
    std::vector<double> score_v;
    std::vector<int64_t> label_v, track;
    for (element e : scores) {
      double x = 0.0;
      if (e.get_double().get(x) != simdjson::SUCCESS) fail(where + ": a score is not a number");
      score_v.push_back(x);
    }
    for (element e : labels) {
      int64_t x = 0;
      if (e.get_int64().get(x) != simdjson::SUCCESS) fail(where + ": a label is not an integer");
      label_v.push_back(x);
    }
    if (has_ids) {
      for (element e : ids) {
        int64_t x = 0;
        if (e.get_int64().get(x) != simdjson::SUCCESS)
          fail(where + ": a global id is not an integer");
        track.push_back(x);
      }
    }
    std::vector<ScoredInstance> preds;
    size_t k = 0;
    for (element v : vectors) {
      const std::string loc = where + " vector " + std::to_string(k);
      ScoredInstance p;
      p.score = score_v[k];
      const int64_t lab = label_v[k];
      DTCL_CHECK(lab >= 0 && lab < static_cast<int64_t>(label_map.size()), ErrorKind::kData, path,
                 loc, ": label ", lab, " is not one of their ", label_map.size(),
                 " classes (0 ped_crossing, 1 divider, 2 boundary)");
      p.label = label_map[static_cast<size_t>(lab)];
      array pts;
      if (v.get_array().get(pts) != simdjson::SUCCESS) fail(loc + " is not a list of points");
      for (element pt : pts) {
        array xy;
        double c[2] = {0, 0};
        size_t n = 0;
        if (pt.get_array().get(xy) != simdjson::SUCCESS) fail(loc + ": a point is not [x, y]");
        for (element e : xy) {
          if (n < 2 && e.get_double().get(c[n]) != simdjson::SUCCESS)
            fail(loc + ": a coordinate is not a number");
          ++n;
        }
        if (n < 2) fail(loc + ": a point has fewer than 2 coordinates");
        p.points.push_back(to_ours({c[0], c[1]}, turn));
      }
      preds.push_back(std::move(p));
      ++k;
    }
    any_ids = any_ids || has_ids;
    DTCL_CHECK(!any_ids || has_ids || preds.empty(), ErrorKind::kData, path, where,
               " has no \"global_ids\" but an earlier sample has");
    out.tokens.push_back(token);
    out.vectors.push_back(std::move(preds));
    out.track_ids.push_back(std::move(track));
  }
  if (!any_ids) out.track_ids.clear();
  out.sequence.missing = out.tokens.empty() ? "the file has no samples"
                                            : "sample " + out.tokens[0] + " has no \"scene_token\"";
  return out;
}

void write_submission_vector(const std::string& path, const ResultsFile& results,
                             const std::vector<std::string>& class_names,
                             const std::array<double, 4>& range) {
  const bool turn = turns_to_ego_axes(range);
  std::vector<int> label_map;  // our label → their id
  for (const std::string& n : class_names) {
    const auto& theirs = submission_class_names();
    auto it = std::find(theirs.begin(), theirs.end(), n);
    label_map.push_back(it == theirs.end() ? -1 : static_cast<int>(it - theirs.begin()));
  }
  const bool ids = !results.track_ids.empty();
  nlohmann::json meta = results.meta.is_object() ? results.meta : nlohmann::json::object();
  meta["output_format"] = "vector";
  std::string out = "{\"meta\": " + meta.dump() + ", \"results\": {";
  for (size_t s = 0; s < results.tokens.size(); ++s) {
    if (s) out.append(", ");
    out.append(nlohmann::json(results.tokens[s]).dump()).append(": {\"vectors\": [");
    std::string scores, labels, gids;
    for (size_t k = 0; k < results.vectors[s].size(); ++k) {
      const ScoredInstance& p = results.vectors[s][k];
      DTCL_CHECK(
          p.label >= 0 && p.label < static_cast<int>(label_map.size()) &&
              label_map[static_cast<size_t>(p.label)] >= 0,
          ErrorKind::kData, results.tokens[s], "vector ", k, ": class ",
          p.label >= 0 && p.label < static_cast<int>(class_names.size())
              ? class_names[static_cast<size_t>(p.label)]
              : std::to_string(p.label),
          " has no StreamMapNet / MapTracker id (they have ped_crossing, divider, boundary)");
      if (k) {
        out.append(", ");
        scores.append(", ");
        labels.append(", ");
        gids.append(", ");
      }
      out.push_back('[');
      for (size_t i = 0; i < p.points.size(); ++i) {
        if (i) out.append(", ");
        const Point2 q = to_theirs(p.points[i], turn);
        out.push_back('[');
        append_double(out, q.x);
        out.append(", ");
        append_double(out, q.y);
        out.push_back(']');
      }
      out.push_back(']');
      append_double(scores, p.score);
      labels.append(std::to_string(label_map[static_cast<size_t>(p.label)]));
      if (ids) gids.append(std::to_string(results.track_ids[s][k]));
    }
    out.append("], \"scores\": [")
        .append(scores)
        .append("], \"labels\": [")
        .append(labels)
        .append("]");
    if (ids) out.append(", \"global_ids\": [").append(gids).append("]");
    out.push_back('}');
  }
  out.append("}}\n");
  io::write_file_atomic(path, out);
}

}  // namespace dtcl::eval
