// `cullkit bench --html`: one self-contained page (bench_report.hpp). Everything is inline (the
// pictures and the animation as data: URIs, the style and a small script), and a
// Content-Security-Policy forbids every fetch, so the page opens the same offline, from a mail
// attachment or from a CI artifact.
#include "bench_report.hpp"

#include "base64.hpp"

#include <sstream>

namespace cullkit::cli {
namespace {

std::string escape(std::string_view text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(' ');
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(' ') - b + 1);
}

// The cells of one Markdown table row "| a | b |".
std::vector<std::string> row_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = line.find('|');
  while (start != std::string::npos) {
    const std::size_t end = line.find('|', start + 1);
    if (end == std::string::npos) break;
    cells.push_back(trim(line.substr(start + 1, end - start - 1)));
    start = end;
  }
  return cells;
}

// The Markdown table (header, separator, rows) as an HTML table; the first two columns (scene,
// structure) are text, the rest numbers (right-aligned, as the Markdown's "---:").
std::string html_table(const std::string& markdown) {
  std::istringstream in(markdown);
  std::string line;
  std::ostringstream t;
  t << "<table id=\"summary\">\n";
  int row = 0;
  while (std::getline(in, line)) {
    if (line.rfind('|', 0) != 0) continue;
    ++row;
    if (row == 2) continue;  // the |---| separator
    const std::vector<std::string> cells = row_cells(line);
    t << (row == 1 ? "<thead><tr>" : "<tr>");
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const char* tag = row == 1 ? "th" : "td";
      t << "<" << tag << (row > 1 && c >= 2 ? " class=\"num\"" : "") << ">" << escape(cells[c]) << "</" << tag
        << ">";
    }
    t << (row == 1 ? "</tr></thead>\n<tbody>\n" : "</tr>\n");
  }
  t << "</tbody>\n</table>\n";
  return t.str();
}

constexpr const char* kStyle =
    R"(body{font:15px/1.45 system-ui,sans-serif;margin:1.5em auto;max-width:1200px;padding:0 1em;color:#1d2330;background:#fafbfc}
h1{font-size:1.6em;margin-bottom:.2em}h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #d0d5dd}
.scroll{overflow-x:auto;border:1px solid #d0d5dd;background:#fff}
table{border-collapse:collapse;font-size:13px;white-space:nowrap}
th,td{padding:3px 8px;border-bottom:1px solid #e6e9ef}th{background:#eef1f5;position:sticky;top:0;text-align:left}
td.num{text-align:right;font-variant-numeric:tabular-nums}tbody tr:hover{background:#f3f6fb}
figure{margin:.8em 0}img.media{max-width:100%;height:auto;display:block;border:1px solid #d0d5dd;image-rendering:auto}
figcaption{font-size:13px;color:#566}.stills{display:grid;grid-template-columns:repeat(auto-fill,minmax(440px,1fr));gap:12px}
)";

// Checks, once the page has loaded, that every embedded picture decodes to something (drawn
// into a canvas, which decodes it at once: not one flat colour) and, where the browser has
// ImageDecoder, counts the animation's frames. Results land on <body> as data-media-*
// attributes and failures on the console, so a headless browser can verify the page; a timer
// stays pending until the count is in, so `--dump-dom` (virtual time) waits for it.
constexpr const char* kScript = R"(window.addEventListener('load', function () {
  const body = document.body.dataset;
  const failed = [];
  const canvas = document.createElement('canvas');
  const imgs = Array.from(document.querySelectorAll('img.media'));
  for (const img of imgs) {
    let ok = img.complete && img.naturalWidth > 0;
    if (ok) {
      canvas.width = img.naturalWidth;
      canvas.height = img.naturalHeight;
      const ctx = canvas.getContext('2d', {willReadFrequently: true});
      ctx.drawImage(img, 0, 0);
      const px = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
      let lo = 255, hi = 0;
      for (let k = 0; k < px.length; k += 4) { lo = Math.min(lo, px[k]); hi = Math.max(hi, px[k]); }
      ok = hi > lo;
    }
    if (!ok) failed.push(img.id);
  }
  body.mediaDecoded = String(imgs.length - failed.length);
  body.mediaFailed = String(failed.length);
  if (failed.length) console.error('cullkit report: pictures that did not decode: ' + failed.join(', '));
  const video = document.getElementById('video');
  let pending = false;
  if (video && 'ImageDecoder' in window) {
    pending = true;
    const b64 = video.src.slice(video.src.indexOf(',') + 1);
    const bytes = Uint8Array.from(atob(b64), function (c) { return c.charCodeAt(0); });
    const dec = new ImageDecoder({data: bytes, type: 'image/webp'});
    dec.tracks.ready.then(function () { return dec.completed; }).then(function () {
      video.dataset.frames = String(dec.tracks.selectedTrack.frameCount);
      dec.close();
    }).catch(function (e) {
      console.error('cullkit report: the animation did not decode: ' + e);
    }).finally(function () { pending = false; });
  }
  let polls = 0;
  (function wait() {
    if (pending && polls++ < 400) setTimeout(wait, 25); else body.mediaChecked = 'yes';
  })();
});
)";

std::string img_tag(const char* id, std::string_view mime, std::string_view bytes, int width, int height,
                    const std::string& alt) {
  std::ostringstream s;
  s << "<img class=\"media\" id=\"" << id << "\" src=\"" << data_uri(mime, bytes) << "\"";
  if (width > 0 && height > 0) s << " width=\"" << width << "\" height=\"" << height << "\"";
  s << " alt=\"" << escape(alt) << "\">";
  return s.str();
}

}  // namespace

std::string bench_html(const std::string& title, const std::string& preface, const std::string& markdown,
                       const BenchHtmlMedia& media) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src data:; "
       "style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
    << "<title>" << escape(title) << "</title>\n<style>\n"
    << kStyle << "</style>\n</head>\n<body>\n<h1>" << escape(title) << "</h1>\n<p>" << escape(preface)
    << "</p>\n";
  h << "<h2>Summary</h2>\n<div class=\"scroll\">\n" << html_table(markdown) << "</div>\n";
  if (!media.video_webp.empty()) {
    h << "<h2>Flythrough</h2>\n<figure>"
      << img_tag("video", "image/webp", media.video_webp, media.video_width, media.video_height,
                 "animated flythrough: " + media.video_caption)
      << "<figcaption>" << escape(media.video_caption) << "</figcaption></figure>\n";
  }
  if (!media.plot_png.empty()) {
    h << "<h2>Per-frame plots</h2>\n<figure>"
      << img_tag("plot", "image/png", media.plot_png, 1000, 640, "per-frame cull time and culled fraction")
      << "</figure>\n";
  }
  if (!media.stills.empty()) {
    h << "<h2>Frames</h2>\n<div class=\"stills\">\n";
    for (const VideoStill& s : media.stills) {
      const std::string id = "frame-" + std::to_string(s.frame);
      h << "<figure>"
        << img_tag(id.c_str(), "image/png", s.png, media.video_width, media.video_height,
                   "frame " + std::to_string(s.frame))
        << "<figcaption>frame " << s.frame << "</figcaption></figure>\n";
    }
    h << "</div>\n";
  }
  h << "<script>\n" << kScript << "</script>\n</body>\n</html>\n";
  return h.str();
}

}  // namespace cullkit::cli
