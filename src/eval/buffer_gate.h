// MapTR's pair gate: a prediction and a GT may only be matched when their
// (resampled) polylines buffered by 2 m, with flat caps and mitre joins
// (mitre limit 5), intersect; touching counts. GEOS decides, exactly as
// shapely does for MapTR. Consequences: a zero-length line never matches
// anything, and short pieces lying end to end with a gap never match.
//
// Most pairs that reach the gate are near-identical lines; for those a
// geometric proof of intersection (a vertex of one line well inside the
// other's buffer, away from its flat caps) answers without building buffers.
// Everything else is sent to GEOS, so the answer is always GEOS's.
//
//   dtcl::eval::BufferGate gate(2.0);
//   bool ok = gate.intersects(pred_pts, gt_pts);   // one per thread
#pragma once

#include <cstdint>

#include "core/geometry/polyline.h"
#include "eval/chamfer.h"

namespace dtcl::eval {

/// A polyline prepared for the gate: its points, length and (lazily) its
/// GEOS buffer. Owned by one BufferGate's thread; not copyable.
class GateLine {
 public:
  explicit GateLine(const PointSet& pts) : pts_(&pts) {}
  ~GateLine();
  GateLine(const GateLine&) = delete;
  GateLine& operator=(const GateLine&) = delete;
  GateLine(GateLine&& o) noexcept;
  GateLine& operator=(GateLine&&) = delete;

  const PointSet& points() const { return *pts_; }
  double length() const;

 private:
  friend class BufferGate;
  const PointSet* pts_;
  mutable double length_ = -1.0;
  mutable void* buffer_ = nullptr;  // GEOSGeometry*, built on first use
  mutable void* ctx_ = nullptr;     // the GEOS context that owns buffer_
};

struct GateStats {
  int64_t calls = 0;    ///< intersects() calls
  int64_t proved = 0;   ///< answered by the geometric proof
  int64_t geos = 0;     ///< answered by GEOS
  int64_t buffers = 0;  ///< GEOS buffers built
};

/// The buffer gate, one instance per thread (it owns a GEOS context).
class BufferGate {
 public:
  /// `width`: buffer distance in metres (MapTR: 2.0). `use_proof`: try the
  /// geometric proof before GEOS (answers are identical; off for testing).
  explicit BufferGate(double width = 2.0, bool use_proof = true);
  ~BufferGate();
  BufferGate(const BufferGate&) = delete;
  BufferGate& operator=(const BufferGate&) = delete;

  /// True when buffer(a) and buffer(b) intersect.
  bool intersects(const GateLine& a, const GateLine& b);

  const GateStats& stats() const { return stats_; }

 private:
  void* buffer_of(const GateLine& line);
  bool proved_by_vertex(const GateLine& from, const GateLine& into) const;

  double width_;
  bool use_proof_;
  void* ctx_;     // GEOSContextHandle_t
  void* params_;  // GEOSBufferParams*
  GateStats stats_;
};

}  // namespace dtcl::eval
