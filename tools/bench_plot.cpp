// `cullkit bench --plot`: per-frame cull time, culled fraction and occlusion share (bench_report.hpp).
#include "bench_report.hpp"

#include "plot.hpp"

#include <algorithm>

namespace cullkit::cli {

Framebuffer bench_plot(const std::vector<RunRecord>& runs, bool several_scenes, bool validate,
                       const std::string& title) {
  PlotPanel time_panel{"cull ms per frame", {}};
  PlotPanel frac_panel{"culled fraction", {}};
  PlotPanel share_panel{"occlusion share of hidden frustum survivors (objects)", {}};
  for (const RunRecord& r : runs) {
    PlotSeries t{several_scenes ? r.scene + " " + r.structure : r.structure, {}};
    PlotSeries c{t.label, {}};
    PlotSeries sh{t.label, {}};
    for (const FrameRecord& f : r.frames) {
      t.y.push_back(f.total_ms);
      c.y.push_back(1.0 -
                    static_cast<double>(f.kept) / std::max<double>(1.0, static_cast<double>(r.objects)));
      sh.y.push_back(f.share.objects.share());  // NaN where nothing was hidden: a gap
    }
    time_panel.series.push_back(std::move(t));
    frac_panel.series.push_back(std::move(c));
    share_panel.series.push_back(std::move(sh));
  }
  std::vector<PlotPanel> panels{time_panel, frac_panel};
  if (validate) panels.push_back(share_panel);
  return draw_plot(panels, title, "frame along the camera path", 1000, 640);
}

}  // namespace cullkit::cli
