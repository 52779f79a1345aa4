#include "eval/map_json.h"

#include <simdjson.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <unordered_map>
#include <unordered_set>

#include "core/error.h"
#include "core/huge_pages.h"
#include "core/io/atomic_file.h"

namespace dtcl::eval {
namespace {

using simdjson::dom::array;
using simdjson::dom::element;
using simdjson::dom::object;

// Where a vector is in its file ("sample T vector i"). Error texts are
// only formatted on failure: a nuScenes-val results file has 300k vectors
// and 6M points, and building a string per point cost more than parsing.
struct VectorLoc {
  const std::string& token;
  size_t index;
  std::string str(const char* suffix = "") const {
    return "sample " + token + " vector " + std::to_string(index) + suffix;
  }
};

struct Reader {
  const std::string& path;
  const std::vector<std::string>& class_names;
  std::unordered_map<std::string, int> class_index;

  Reader(const std::string& p, const std::vector<std::string>& names)
      : path(p), class_names(names) {
    for (size_t i = 0; i < names.size(); ++i) class_index[names[i]] = static_cast<int>(i);
  }

  [[noreturn]] void fail(const std::string& what) const { DTCL_FAIL(ErrorKind::kData, path, what); }

  object as_object(element e, const char* what) const {
    object o;
    if (e.get_object().get(o) != simdjson::SUCCESS) fail(std::string(what) + " is not an object");
    return o;
  }
  array as_array(element e, const std::string& what) const {
    array a;
    if (e.get_array().get(a) != simdjson::SUCCESS) fail(what + " is not an array");
    return a;
  }
  array as_array(element e, const VectorLoc& loc, const char* suffix) const {
    array a;
    if (e.get_array().get(a) != simdjson::SUCCESS) fail(loc.str(suffix) + " is not an array");
    return a;
  }
  /// o[key], or a failure with the message `missing()` where there is none.
  template <class Missing>
  element field(object o, const char* key, Missing&& missing) const {
    element e;
    if (o[key].get(e) != simdjson::SUCCESS) fail(missing());
    return e;
  }
  element vectors_of(object sample, const std::string& token) const {
    return field(sample, "vectors", [&] { return "sample " + token + " has no \"vectors\""; });
  }
  double as_number(element e, const VectorLoc& loc, const char* suffix) const {
    double v = 0.0;
    if (e.get_double().get(v) != simdjson::SUCCESS) fail(loc.str(suffix) + " is not a number");
    return v;
  }

  std::string token_of(object sample, size_t index) const {
    std::string_view tok;
    if (sample["sample_token"].get_string().get(tok) != simdjson::SUCCESS) {
      fail("sample " + std::to_string(index) + " has no string \"sample_token\"");
    }
    return std::string(tok);
  }

  int label_of(object vec, const VectorLoc& loc) const {
    int64_t type = 0;
    if (vec["type"].get_int64().get(type) == simdjson::SUCCESS) {
      return type >= 0 && type < static_cast<int64_t>(class_names.size()) ? static_cast<int>(type)
                                                                          : -1;
    }
    std::string_view name;
    if (vec["cls_name"].get_string().get(name) == simdjson::SUCCESS) {
      auto it = class_index.find(std::string(name));
      return it == class_index.end() ? -1 : it->second;
    }
    fail(loc.str(" has neither an integer \"type\" nor a \"cls_name\""));
  }

  Polyline points_of(object vec, const VectorLoc& loc) const {
    const element pts_el = field(vec, "pts", [&] { return loc.str(" has no \"pts\""); });
    const array pts = as_array(pts_el, loc, ".pts");
    Polyline line;
    line.reserve(pts.size());
    for (element pt : pts) {
      array xy = as_array(pt, loc, ".pts[i]");
      double c[2];
      size_t k = 0;
      for (element v : xy) {
        if (k < 2) c[k] = as_number(v, loc, ".pts[i]");
        ++k;
      }
      if (k < 2) fail(loc.str(" has a point with ") + std::to_string(k) + " coordinate(s)");
      line.push_back({c[0], c[1]});
    }
    return line;
  }

  // The sample's scene and pose into `seq` (all-or-none per file: the
  // first sample decides whether the file has them).
  void sequence_of(object sample, const std::string& token, size_t index, SequenceInfo& seq) const {
    std::string_view scene;
    element pose;
    const bool has_scene = sample["scene_token"].get_string().get(scene) == simdjson::SUCCESS;
    const bool has_pose = sample["model2global"].get(pose) == simdjson::SUCCESS;
    if (index == 0 && !has_scene && !has_pose) {
      seq.missing = "sample " + token + " has no \"scene_token\"";
    }
    if (!seq.missing.empty()) {
      if (has_scene || has_pose)
        fail("sample " + token +
             " has \"scene_token\" / \"model2global\" but the first sample has not; give them for "
             "every sample or none");
      return;
    }
    if (!has_scene) fail("sample " + token + " has no string \"scene_token\"");
    if (!has_pose) fail("sample " + token + " has no \"model2global\"");
    SequenceFrame f;
    f.scene = std::string(scene);
    const std::string where = "sample " + token + " \"model2global\"";
    object po = as_object(pose, "\"model2global\"");
    element rot, tr;
    if (po["rotation"].get(rot) != simdjson::SUCCESS ||
        po["translation"].get(tr) != simdjson::SUCCESS) {
      fail(where + " needs \"rotation\" (3 x 3) and \"translation\" (3)");
    }
    size_t r = 0;
    for (element row : as_array(rot, where + ".rotation")) {
      size_t c = 0;
      for (element v : as_array(row, where + ".rotation[i]")) {
        double x = 0.0;
        if (r >= 3 || c >= 3 || v.get_double().get(x) != simdjson::SUCCESS) {
          fail(where + ".rotation must be 3 rows of 3 numbers");
        }
        f.pose.rotation[3 * r + c] = x;
        ++c;
      }
      if (c != 3) fail(where + ".rotation must be 3 rows of 3 numbers");
      ++r;
    }
    if (r != 3) fail(where + ".rotation must be 3 rows of 3 numbers");
    size_t k = 0;
    for (element v : as_array(tr, where + ".translation")) {
      double x = 0.0;
      if (k >= 3 || v.get_double().get(x) != simdjson::SUCCESS)
        fail(where + ".translation must be 3 numbers");
      f.pose.translation[k++] = x;
    }
    if (k != 3) fail(where + ".translation must be 3 numbers");
    for (double x : f.pose.rotation) {
      if (!std::isfinite(x)) fail(where + " has a non-finite value");
    }
    for (double x : f.pose.translation) {
      if (!std::isfinite(x)) fail(where + " has a non-finite value");
    }
    seq.frames.push_back(std::move(f));
  }

  template <typename Fn>
  void each_vector(element vectors, const std::string& token, Fn&& fn) const {
    size_t i = 0;
    for (element v : as_array(vectors, "sample " + token + " \"vectors\"")) {
      fn(as_object(v, "a vector"), VectorLoc{token, i++});
    }
  }
};

// Reads and parses `path`. The file buffer and the parser's buffers (sized
// for this file by allocate()) are put on huge pages before they are first
// written: on the nuScenes-val-sized results file (272 MB) that halves the
// read time (docs/eval.md).
element parse(simdjson::dom::parser& parser, simdjson::padded_string& text,
              const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  DTCL_CHECK(f != nullptr, ErrorKind::kIo, path, "cannot read the file");
  long size = -1;
  if (std::fseek(f, 0, SEEK_END) == 0) size = std::ftell(f);
  std::rewind(f);
  if (size < 0) {
    std::fclose(f);
    DTCL_FAIL(ErrorKind::kIo, path, "cannot read the file");
  }
  const size_t n = static_cast<size_t>(size);
  text = simdjson::padded_string(n);
  advise_huge_pages(text.data(), n);
  const size_t got = n > 0 ? std::fread(text.data(), 1, n, f) : 0;
  std::fclose(f);
  DTCL_CHECK(got == n, ErrorKind::kIo, path, "cannot read the file (", got, " of ", n, " bytes)");
  if (n > 0 && parser.allocate(n) == simdjson::SUCCESS) {
    advise_huge_pages(parser.doc.tape.get(), (n + 3) * sizeof(uint64_t));
    advise_huge_pages(parser.doc.string_buf.get(), 5 * n / 3);
    advise_huge_pages(parser.implementation->structural_indexes.get(), n * sizeof(uint32_t));
  }
  element doc;
  const auto err = parser.parse(text).get(doc);
  if (err != simdjson::SUCCESS) {
    DTCL_FAIL(ErrorKind::kData, path, "invalid JSON: ", simdjson::error_message(err));
  }
  return doc;
}

// A parsed file: the parser and the text its elements point into.
struct ParsedFile {
  simdjson::dom::parser parser;
  simdjson::padded_string text;
  element doc;
  explicit ParsedFile(const std::string& path) : doc(parse(parser, text, path)) {}
};

void append_double(std::string& out, double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);  // shortest round-trip, like repr
  std::string_view s(buf, static_cast<size_t>(r.ptr - buf));
  out.append(s);
  if (s.find_first_of(".en") == std::string_view::npos) out.append(".0");
}

void append_string(std::string& out, const std::string& s) { out.append(nlohmann::json(s).dump()); }

// ", "scene_token": S, "model2global": {...}" of sample s, if the file has them.
void append_sequence(std::string& out, const SequenceInfo& seq, size_t s) {
  if (s >= seq.frames.size()) return;
  const SequenceFrame& f = seq.frames[s];
  out.append(", \"scene_token\": ");
  append_string(out, f.scene);
  out.append(", \"model2global\": {\"rotation\": [");
  for (size_t r = 0; r < 3; ++r) {
    if (r) out.append(", ");
    out.push_back('[');
    for (size_t c = 0; c < 3; ++c) {
      if (c) out.append(", ");
      append_double(out, f.pose.rotation[3 * r + c]);
    }
    out.push_back(']');
  }
  out.append("], \"translation\": [");
  for (size_t k = 0; k < 3; ++k) {
    if (k) out.append(", ");
    append_double(out, f.pose.translation[k]);
  }
  out.append("]}");
}

void append_vector(std::string& out, const Polyline& pts, int label,
                   const std::vector<std::string>& class_names, const double* score,
                   const std::string& token, const int64_t* track_id = nullptr) {
  DTCL_CHECK(label >= 0 && label < static_cast<int>(class_names.size()), ErrorKind::kData, token,
             "vector label ", label, " is not one of the ", class_names.size(), " classes");
  out.append("{\"pts\": [");
  for (size_t i = 0; i < pts.size(); ++i) {
    if (i) out.append(", ");
    out.push_back('[');
    append_double(out, pts[i].x);
    out.append(", ");
    append_double(out, pts[i].y);
    out.push_back(']');
  }
  out.append("], \"pts_num\": ").append(std::to_string(pts.size()));
  out.append(", \"cls_name\": ");
  append_string(out, class_names[static_cast<size_t>(label)]);
  out.append(", \"type\": ").append(std::to_string(label));
  if (score != nullptr) {
    out.append(", \"confidence_level\": ");
    append_double(out, *score);
  }
  if (track_id != nullptr) out.append(", \"track_id\": ").append(std::to_string(*track_id));
  out.push_back('}');
}

// `{"sample_token": <token>[, scene / pose], "vectors": [` of sample s.
void append_sample_head(std::string& out, const std::string& token, const SequenceInfo& seq,
                        size_t s) {
  out.append("{\"sample_token\": ");
  append_string(out, token);
  append_sequence(out, seq, s);
  out.append(", \"vectors\": [");
}

void check_sequence(const SequenceInfo& seq, size_t n, const std::string& path) {
  DTCL_CHECK(seq.frames.empty() || seq.frames.size() == n, ErrorKind::kRuntime, path, "has ",
             seq.frames.size(), " scene / pose entries for ", n, " samples");
}

}  // namespace

GtFile read_gt_file(const std::string& path, const std::vector<std::string>& class_names) {
  const ParsedFile file(path);
  Reader rd(path, class_names);
  object root = rd.as_object(file.doc, "the GT file");
  element gts = rd.field(root, "GTs", [] { return "no \"GTs\" key (not a MapTR GT file)"; });
  GtFile out;
  size_t index = 0;
  for (element s : rd.as_array(gts, "\"GTs\"")) {
    object sample = rd.as_object(s, "a GT sample");
    std::string token = rd.token_of(sample, index);
    rd.sequence_of(sample, token, index++, out.sequence);
    std::vector<MapInstance> insts;
    rd.each_vector(rd.vectors_of(sample, token), token, [&](object v, const VectorLoc& loc) {
      insts.push_back({rd.label_of(v, loc), rd.points_of(v, loc)});
    });
    out.tokens.push_back(std::move(token));
    out.vectors.push_back(std::move(insts));
  }
  if (out.tokens.empty()) out.sequence.missing = "the file has no samples";
  return out;
}

ResultsFile read_results_file(const std::string& path,
                              const std::vector<std::string>& class_names) {
  const ParsedFile file(path);
  Reader rd(path, class_names);
  object root = rd.as_object(file.doc, "the results file");
  ResultsFile out;
  element meta;
  if (root["meta"].get(meta) == simdjson::SUCCESS) {
    out.meta = nlohmann::json::parse(simdjson::to_string(meta));
  }
  element results =
      rd.field(root, "results", [] { return "no \"results\" key (not a MapTR results file)"; });
  // "track_id": the first vector of the file decides whether it has them.
  int has_ids = -1;
  auto read_vectors = [&](element vectors, const std::string& token) {
    std::vector<ScoredInstance> preds;
    std::vector<int64_t> ids;
    rd.each_vector(vectors, token, [&](object v, const VectorLoc& loc) {
      element id_el;
      const bool has = v["track_id"].get(id_el) == simdjson::SUCCESS;
      if (has_ids < 0) has_ids = has ? 1 : 0;
      if (has != (has_ids == 1)) {
        rd.fail(loc.str(has ? " has a \"track_id\" but the file's first vector has not"
                            : " has no \"track_id\" but the file's first vector has one"));
      }
      if (has) {
        int64_t id = 0;
        if (id_el.get_int64().get(id) != simdjson::SUCCESS)
          rd.fail(loc.str(".track_id is not an integer"));
        ids.push_back(id);
      }
      element score_el =
          rd.field(v, "confidence_level", [&] { return loc.str(" has no \"confidence_level\""); });
      ScoredInstance p;
      p.label = rd.label_of(v, loc);
      p.score = rd.as_number(score_el, loc, ".confidence_level");
      p.points = rd.points_of(v, loc);
      preds.push_back(std::move(p));
    });
    out.tokens.push_back(token);
    out.vectors.push_back(std::move(preds));
    out.track_ids.push_back(std::move(ids));
  };
  if (results.is_object()) {
    for (auto field : rd.as_object(results, "\"results\"")) {
      const std::string token(field.key);
      element vectors = field.value;
      object o;
      if (vectors.get_object().get(o) == simdjson::SUCCESS) {
        vectors = rd.vectors_of(o, token);
        rd.sequence_of(o, token, out.tokens.size(), out.sequence);
      } else if (out.tokens.empty()) {
        out.sequence.missing = "sample " + token + " has no \"scene_token\"";
      } else if (out.sequence.missing.empty()) {
        rd.fail("sample " + token + " has no \"scene_token\" but the first sample has one");
      }
      read_vectors(vectors, token);
    }
  } else {
    size_t index = 0;
    for (element s : rd.as_array(results, "\"results\"")) {
      object sample = rd.as_object(s, "a results sample");
      const std::string token = rd.token_of(sample, index);
      rd.sequence_of(sample, token, index++, out.sequence);
      read_vectors(rd.vectors_of(sample, token), token);
    }
  }
  if (has_ids != 1) out.track_ids.clear();
  if (out.tokens.empty()) out.sequence.missing = "the file has no samples";
  return out;
}

void write_gt_file(const std::string& path, const GtFile& gt,
                   const std::vector<std::string>& class_names) {
  check_sequence(gt.sequence, gt.tokens.size(), path);
  std::string out = "{\"GTs\": [";
  for (size_t s = 0; s < gt.tokens.size(); ++s) {
    if (s) out.append(", ");
    append_sample_head(out, gt.tokens[s], gt.sequence, s);
    for (size_t k = 0; k < gt.vectors[s].size(); ++k) {
      if (k) out.append(", ");
      const MapInstance& m = gt.vectors[s][k];
      append_vector(out, m.points, m.label, class_names, nullptr, gt.tokens[s]);
    }
    out.append("]}");
  }
  out.append("]}\n");
  io::write_file_atomic(path, out);
}

void write_results_file(const std::string& path, const ResultsFile& results,
                        const std::vector<std::string>& class_names) {
  check_sequence(results.sequence, results.tokens.size(), path);
  const bool ids = !results.track_ids.empty();
  DTCL_CHECK(!ids || results.track_ids.size() == results.tokens.size(), ErrorKind::kRuntime, path,
             "has track identities for ", results.track_ids.size(), " of ", results.tokens.size(),
             " samples");
  std::string out = "{\"meta\": ";
  out.append(results.meta.dump());
  out.append(", \"results\": [");
  for (size_t s = 0; s < results.tokens.size(); ++s) {
    if (s) out.append(", ");
    append_sample_head(out, results.tokens[s], results.sequence, s);
    DTCL_CHECK(!ids || results.track_ids[s].size() == results.vectors[s].size(),
               ErrorKind::kRuntime, path, "sample ", results.tokens[s], " has ",
               results.track_ids[s].size(), " track identities for ", results.vectors[s].size(),
               " vectors");
    for (size_t k = 0; k < results.vectors[s].size(); ++k) {
      if (k) out.append(", ");
      const ScoredInstance& p = results.vectors[s][k];
      append_vector(out, p.points, p.label, class_names, &p.score, results.tokens[s],
                    ids ? &results.track_ids[s][k] : nullptr);
    }
    out.append("]}");
  }
  out.append("]}\n");
  io::write_file_atomic(path, out);
}

nlohmann::json make_results_meta(const std::string& config_hash,
                                 const std::string& dataset_cache_hash,
                                 const std::string& checkpoint) {
  return {{"use_lidar", false},
          {"use_camera", true},
          {"use_radar", false},
          {"use_map", false},
          {"use_external", false},
          {"config_hash", config_hash},
          {"dataset_cache_hash", dataset_cache_hash},
          {"checkpoint", checkpoint}};
}

std::vector<EvalSample> pair_by_token(GtFile gt, ResultsFile results) {
  std::unordered_map<std::string, size_t> res_index;
  for (size_t i = 0; i < results.tokens.size(); ++i) {
    DTCL_CHECK(res_index.emplace(results.tokens[i], i).second, ErrorKind::kData, "results",
               "sample token ", results.tokens[i], " appears twice");
  }
  std::unordered_set<std::string> gt_tokens;
  size_t missing = 0;
  std::string first_missing;
  for (const std::string& t : gt.tokens) {
    DTCL_CHECK(gt_tokens.insert(t).second, ErrorKind::kData, "GT", "sample token ", t,
               " appears twice");
    if (!res_index.count(t)) {
      if (missing++ == 0) first_missing = t;
    }
  }
  size_t extra = 0;
  std::string first_extra;
  for (const std::string& t : results.tokens) {
    if (!gt_tokens.count(t)) {
      if (extra++ == 0) first_extra = t;
    }
  }
  if (missing || extra) {
    std::string msg = "the results do not cover the GT samples: " + std::to_string(missing) +
                      " GT sample(s) missing from the results, " + std::to_string(extra) +
                      " result sample(s) not in the GT";
    if (missing) msg += "; first missing: " + first_missing;
    if (extra) msg += "; first extra: " + first_extra;
    DTCL_FAIL(ErrorKind::kData, "results", msg);
  }
  std::vector<EvalSample> out(gt.tokens.size());
  for (size_t s = 0; s < gt.tokens.size(); ++s) {
    out[s].token = gt.tokens[s];
    out[s].gts = std::move(gt.vectors[s]);
    out[s].preds = std::move(results.vectors[res_index.at(gt.tokens[s])]);
  }
  return out;
}

nlohmann::json metrics_to_json(const EvalResult& r, const EvalOptions& options) {
  nlohmann::json ap = nlohmann::json::object(), ap_mean = nlohmann::json::object(),
                 num_gts = nlohmann::json::object(), num_preds = nlohmann::json::object();
  for (size_t c = 0; c < r.class_names.size(); ++c) {
    nlohmann::json per_t = nlohmann::json::object();
    for (size_t t = 0; t < r.thresholds.size(); ++t)
      per_t[threshold_key(r.thresholds[t])] = r.ap[c][t];
    ap[r.class_names[c]] = per_t;
    ap_mean[r.class_names[c]] = r.ap_mean[c];
    num_gts[r.class_names[c]] = r.num_gts[c];
    num_preds[r.class_names[c]] = r.num_preds[c];
  }
  return {{"AP", ap},
          {"AP_mean", ap_mean},
          {"mAP", r.map},
          {"num_gts", num_gts},
          {"num_preds", num_preds},
          {"thresholds", r.thresholds},
          {"num_samples", r.num_samples},
          {"seconds", r.seconds},
          {"protocol",
           {{"metric", "chamfer"},
            {"num_sample_points", options.num_sample_points},
            {"gate", "buffer " + std::to_string(options.gate_width) + " m, flat cap, mitre join"},
            {"score_threshold", nullptr},
            {"keep_presampled_predictions", options.keep_presampled_predictions},
            {"ap", "VOC area, float32"}}}};
}

}  // namespace dtcl::eval
