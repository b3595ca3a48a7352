// `cullkit bench` Markdown table: one row per scene and structure (bench_report.hpp).
#include "bench_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace cullkit::cli {
namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

// "1.234 (2.345)": median (p95) of one per-frame value.
template <class Get>
std::string median_p95(const RunRecord& r, Get get) {
  std::vector<double> v;
  for (const FrameRecord& f : r.frames) v.push_back(get(f));
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f (%.3f)", percentile(v, 0.5), percentile(v, 0.95));
  return buf;
}

// "12.3%": a count summed over the frames, as a share of `per_frame` units per frame; "n/a"
// when there are no units (no clusters).
template <class Get>
std::string fraction(const RunRecord& r, std::uint64_t per_frame, Get get) {
  if (per_frame == 0) return "n/a";
  double sum = 0.0;
  for (const FrameRecord& f : r.frames) sum += static_cast<double>(get(f));
  char buf[32];
  std::snprintf(
      buf, sizeof buf, "%.1f%%",
      100.0 * sum / std::max(1.0, static_cast<double>(per_frame) * static_cast<double>(r.frames.size())));
  return buf;
}

// Pooled occlusion share of a run, "55.3% (31469/56909)" (culled / hidden), or "n/a".
std::string share_cell(const std::vector<FrameRecord>& frames, bool clusters, bool validate) {
  OcclusionShare sum;
  for (const FrameRecord& f : frames) sum += clusters ? f.share.clusters : f.share.objects;
  if (!validate || sum.hidden_survivors == 0) return "n/a";
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.1f%% (%llu/%llu)", 100.0 * sum.share(),
                static_cast<unsigned long long>(sum.occlusion_culled),
                static_cast<unsigned long long>(sum.hidden_survivors));
  return buf;
}

// Median (p95) of a draw time, or "n/a" when the frames were not drawn (--no-raster).
template <class Get>
std::string draw_cell(const RunRecord& r, Get get) {
  for (const FrameRecord& f : r.frames) {
    if (!std::isfinite(get(f))) return "n/a";
  }
  return median_p95(r, get);
}

// What culling saved the renderer: 1 - the median over the frames of (kept set draw time /
// whole scene draw time) and the median speed-up; per-frame ratios pair each frame's two draws,
// so a stall on a loaded machine moves one frame's ratio, not the whole figure. "n/a" without
// draws.
std::string saved_cell(const RunRecord& r) {
  std::vector<double> ratio;
  for (const FrameRecord& f : r.frames) {
    if (!std::isfinite(f.raster_ms) || !std::isfinite(f.raster_all_ms) || f.raster_all_ms <= 0.0)
      return "n/a";
    ratio.push_back(f.raster_ms / f.raster_all_ms);
  }
  if (ratio.empty()) return "n/a";
  const double m = percentile(ratio, 0.5);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f%% (%.2fx)", 100.0 * (1.0 - m), m > 0.0 ? 1.0 / m : 0.0);
  return buf;
}

}  // namespace

std::uint64_t bench_false_culls(const std::vector<RunRecord>& runs) {
  std::uint64_t n = 0;
  for (const RunRecord& r : runs) {
    for (const FrameRecord& f : r.frames) n += f.false_culls;
  }
  return n;
}

std::string bench_markdown(const std::vector<RunRecord>& runs, bool validate) {
  std::string md =
      "| scene | structure | build ms | bytes | cull ms median (p95) | frustum ms | portal ms | backface ms "
      "| "
      "occlusion ms | culled: frustum | portal | backface | occlusion | kept | false culls | "
      "occlusion share (culled/hidden) | cluster occlusion share | triangles culled: frustum | portal | "
      "backface | occlusion | triangles kept | clusters culled: frustum | portal | backface | occlusion | "
      "clusters kept | render ms kept median (p95) | render ms whole scene median (p95) | render time "
      "saved (speed-up) |\n";
  md += "|---|---|";
  for (int k = 0; k < 28; ++k) md += "---:|";
  md += "\n";
  for (const RunRecord& r : runs) {
    std::uint64_t false_culls = 0;
    for (const FrameRecord& f : r.frames) false_culls += f.false_culls;
    char head[256];
    std::snprintf(head, sizeof head, "| %s | %s | %.2f | %zu | ", r.scene.c_str(), r.structure.c_str(),
                  r.build_ms, r.bytes);
    std::string row = head;
    row += median_p95(r, [](const FrameRecord& f) { return f.total_ms; }) + " | ";
    row += median_p95(r, [](const FrameRecord& f) { return f.frustum_ms; }) + " | ";
    row += median_p95(r, [](const FrameRecord& f) { return f.portal_ms; }) + " | ";
    row += median_p95(r, [](const FrameRecord& f) { return f.backface_ms; }) + " | ";
    row += median_p95(r, [](const FrameRecord& f) { return f.occlusion_ms; }) + " | ";
    for (int q = 0; q < 4; ++q)
      row += fraction(r, r.objects, [q](const FrameRecord& f) { return f.culled[q]; }) + " | ";
    row += fraction(r, r.objects, [](const FrameRecord& f) { return f.kept; }) + " | ";
    row += (validate ? std::to_string(false_culls) : std::string("n/a")) + " | ";
    row += share_cell(r.frames, false, validate) + " | " + share_cell(r.frames, true, validate) + " | ";
    for (int q = 0; q < 4; ++q) {
      row += fraction(r, r.triangles, [q](const FrameRecord& f) { return f.triangles_culled[q]; }) + " | ";
    }
    row += fraction(r, r.triangles, [](const FrameRecord& f) { return f.triangles_kept; }) + " | ";
    for (int q = 0; q < 4; ++q) {
      row += fraction(r, r.clusters, [q](const FrameRecord& f) { return f.clusters_culled[q]; }) + " | ";
    }
    row += fraction(r, r.clusters, [](const FrameRecord& f) { return f.clusters_kept; }) + " | ";
    row += draw_cell(r, [](const FrameRecord& f) { return f.raster_ms; }) + " | ";
    row += draw_cell(r, [](const FrameRecord& f) { return f.raster_all_ms; }) + " | ";
    row += saved_cell(r) + " |\n";
    md += row;
  }
  return md;
}

}  // namespace cullkit::cli
