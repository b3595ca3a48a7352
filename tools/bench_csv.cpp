// `cullkit bench --csv`: one row per scene, structure and frame (bench_report.hpp).
#include "bench_report.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace cullkit::cli {
namespace {

// RFC 4180 quoting for fields that hold a comma or a quote (scene specs do).
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// The occlusion-share columns after `tightness` (empty without --validate; the shares also when
// nothing was hidden).
void share_csv(std::ostream& out, const OcclusionAccounting& a, bool validate) {
  if (!validate) {
    out << ",,,,,,,";
    return;
  }
  auto share = [&](const OcclusionShare& s) {
    out << ",";
    if (s.hidden_survivors > 0) out << std::to_string(s.share());
  };
  out << "," << a.objects.frustum_survivors << "," << a.objects.hidden_survivors;
  share(a.objects);
  out << "," << a.clusters.frustum_survivors << "," << a.clusters.hidden_survivors << ","
      << a.clusters.occlusion_culled;
  share(a.clusters);
}

}  // namespace

std::string bench_csv(const std::vector<RunRecord>& runs, bool validate) {
  std::ostringstream csv;
  csv << "scene,structure,frame,build_ms,bytes,objects,frustum_ms,portal_ms,backface_ms,occlusion_ms,cull_ms,"
         "objects_kept,clusters_kept,triangles_kept,frustum_culled,portal_culled,backface_culled,"
         "occlusion_culled,raster_ms,oracle_visible,false_culls,tightness,frustum_survivors,hidden_survivors,"
         "occlusion_share,cluster_frustum_survivors,cluster_hidden_survivors,cluster_occlusion_culled,"
         "cluster_occlusion_share,clusters,triangles,frustum_clusters_culled,portal_clusters_culled,"
         "backface_clusters_culled,occlusion_clusters_culled,frustum_triangles_culled,portal_triangles_"
         "culled,"
         "backface_triangles_culled,occlusion_triangles_culled,raster_all_ms,time,update_ms\n";
  for (const RunRecord& r : runs) {
    for (std::size_t k = 0; k < r.frames.size(); ++k) {
      const FrameRecord& f = r.frames[k];
      char buf[512];
      std::snprintf(
          buf, sizeof buf,
          "%s,%s,%zu,%.4f,%zu,%zu,%.5f,%.5f,%.5f,%.5f,%.5f,%llu,%llu,%llu,%llu,%llu,%llu,%llu,",
          csv_field(r.scene).c_str(), r.structure.c_str(), k, r.build_ms, r.bytes, r.objects, f.frustum_ms,
          f.portal_ms, f.backface_ms, f.occlusion_ms, f.total_ms, static_cast<unsigned long long>(f.kept),
          static_cast<unsigned long long>(f.clusters_kept), static_cast<unsigned long long>(f.triangles_kept),
          static_cast<unsigned long long>(f.culled[0]), static_cast<unsigned long long>(f.culled[1]),
          static_cast<unsigned long long>(f.culled[2]), static_cast<unsigned long long>(f.culled[3]));
      csv << buf;
      if (std::isfinite(f.raster_ms)) csv << f.raster_ms;
      csv << ",";
      if (validate) {
        csv << f.oracle_visible << "," << f.false_culls << "," << f.tightness;
      } else {
        csv << ",,";
      }
      share_csv(csv, f.share, validate);
      csv << "," << r.clusters << "," << r.triangles;
      for (const std::uint64_t c : f.clusters_culled) csv << "," << c;
      for (const std::uint64_t t : f.triangles_culled) csv << "," << t;
      csv << ",";
      if (std::isfinite(f.raster_all_ms)) csv << f.raster_all_ms;
      // --animate: the frame's time and the cost of playing it and rebuilding the culler.
      if (std::isfinite(f.time)) {
        csv << "," << f.time << "," << f.update_ms;
      } else {
        csv << ",,";
      }
      csv << "\n";
    }
  }
  return csv.str();
}

}  // namespace cullkit::cli
