// `bench --html`: one self-contained page. Its text holds the Markdown table's rows as an HTML
// table and the plot, stills and animation as data: URIs (decoded here: the embedded WebP is
// the flight); nothing refers to the network. Where Debian's chromium is installed, a real
// headless browser loads the page: the page's own check (every picture decoded, the animation's
// frame count) is read back from the DOM, and the browser's log must hold no console message.
#include "cli_util.hpp"
#include "webp_util.hpp"

#include <gtest/gtest.h>

namespace {

using cullkit::test::decode_webp_animation;
using cullkit::test::run_cli;
using cullkit::test::slurp;
using cullkit::test::TempDir;

std::string base64_decode(const std::string& in) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  int bits = 0;
  std::uint32_t acc = 0;
  for (char c : in) {
    if (c == '=') break;
    const int v = value(c);
    EXPECT_GE(v, 0) << "not base64: '" << c << "'";
    if (v < 0) return out;
    acc = acc << 6 | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>(acc >> bits & 0xff);
    }
  }
  return out;
}

// The payloads of every data: URI of type `mime` in `html`.
std::vector<std::string> data_uris(const std::string& html, const std::string& mime) {
  std::vector<std::string> out;
  const std::string key = "src=\"data:" + mime + ";base64,";
  for (std::size_t p = html.find(key); p != std::string::npos; p = html.find(key, p + 1)) {
    const std::size_t start = p + key.size();
    out.push_back(base64_decode(html.substr(start, html.find('"', start) - start)));
  }
  return out;
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

struct Report {
  TempDir dir{"html"};
  std::string html_file = dir.file("report.html");
  std::string md_file = dir.file("report.md");
  std::string html;
  std::string md;
};

// Two scenes x two structures, 6 frames each: the animation follows bvh (the first structure)
// through both scenes (12 frames).
const Report& report() {
  static Report rep;  // destroyed at exit: its TempDir removes the scratch files
  static const bool made = [] {
    const auto res = run_cli(
        "bench gen:city:n=300,seed=1 gen:rooms:n=60,seed=1 --frames 6 --structure bvh,flat --size 192x108 "
        "--md '" +
            rep.md_file + "' --html '" + rep.html_file + "'",
        rep.dir);
    EXPECT_EQ(res.code, 0) << res.err;
    rep.html = slurp(rep.html_file);
    rep.md = slurp(rep.md_file);
    return true;
  }();
  (void)made;
  return rep;
}

TEST(CliHtml, PageHoldsTheTableAndEmbeddedMedia) {
  const Report& r = report();
  ASSERT_FALSE(r.html.empty());
  EXPECT_EQ(r.html.rfind("<!DOCTYPE html>", 0), 0u);
  // Every Markdown row (scene, structure) is an HTML row with the same cells.
  EXPECT_NE(r.html.find("<table id=\"summary\">"), std::string::npos);
  EXPECT_EQ(count(r.html, "<tr>"), 5u) << "header + 2 scenes x 2 structures";
  for (const char* row :
       {"<tr><td>city:n=300,seed=1</td><td>bvh</td>", "<tr><td>city:n=300,seed=1</td><td>flat</td>",
        "<tr><td>rooms:n=60,seed=1</td><td>bvh</td>", "<tr><td>rooms:n=60,seed=1</td><td>flat</td>"}) {
    EXPECT_NE(r.html.find(row), std::string::npos) << row;
  }
  EXPECT_NE(r.html.find("<th>render ms whole scene median (p95)</th>"), std::string::npos);
  // The Markdown's numbers are the table's: the bvh city row's cells appear verbatim.
  const std::size_t md_row = r.md.find("| city:n=300,seed=1 | bvh |");
  ASSERT_NE(md_row, std::string::npos) << r.md;
  const std::string line = r.md.substr(md_row, r.md.find('\n', md_row) - md_row);
  const std::string build_cell = line.substr(
      line.find("| bvh | ") + 8, line.find(" |", line.find("| bvh | ") + 8) - line.find("| bvh | ") - 8);
  EXPECT_NE(r.html.find("<td>bvh</td><td class=\"num\">" + build_cell + "</td>"), std::string::npos)
      << build_cell;
  // No network: no URL outside data: URIs, and a CSP that forbids fetching.
  EXPECT_EQ(r.html.find("http://"), std::string::npos);
  EXPECT_EQ(r.html.find("https://"), std::string::npos);
  EXPECT_NE(r.html.find("default-src 'none'"), std::string::npos);
  // The animation: 12 frames of the camera and bird's-eye views.
  const auto webps = data_uris(r.html, "image/webp");
  ASSERT_EQ(webps.size(), 1u);
  const auto anim = decode_webp_animation(webps[0]);
  EXPECT_EQ(anim.rgba.size(), 12u);
  EXPECT_EQ(anim.height, 108);
  // The plot and four stills as PNGs (stb_image decodes them).
  const auto pngs = data_uris(r.html, "image/png");
  ASSERT_EQ(pngs.size(), 5u);
  int plots = 0;
  for (const std::string& png : pngs) {
    int w = 0, h = 0, c = 0;
    unsigned char* px = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(png.data()),
                                              static_cast<int>(png.size()), &w, &h, &c, 4);
    ASSERT_NE(px, nullptr);
    stbi_image_free(px);
    if (w == 1000 && h == 640) {
      ++plots;
    } else {
      EXPECT_EQ(w, anim.width);
      EXPECT_EQ(h, anim.height);
    }
  }
  EXPECT_EQ(plots, 1);
  for (const char* id : {"id=\"frame-0\"", "id=\"frame-11\"", "id=\"plot\"", "id=\"video\""}) {
    EXPECT_NE(r.html.find(id), std::string::npos) << id;
  }
}

TEST(CliHtml, HeadlessChromiumDecodesEverythingWithoutErrors) {
  if (std::system("command -v chromium >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "chromium is not installed (scripts/setup.sh installs it): the browser check is skipped";
  }
  const Report& r = report();
  ASSERT_FALSE(r.html.empty());
  TempDir dir("chromium");
  const std::string dom = dir.file("dom.html");
  const std::string log = dir.file("chromium.log");
  // --virtual-time-budget lets the page's async decode checks finish before the DOM is dumped.
  const std::string cmd =
      "timeout 180 chromium --headless=new --disable-gpu --no-sandbox --no-first-run"
      " --user-data-dir='" +
      dir.file("profile") +
      "' --enable-logging=stderr --v=0 --virtual-time-budget=30000 --dump-dom 'file://" + r.html_file +
      "' >'" + dom + "' 2>'" + log + "'";
  const int status = std::system(cmd.c_str());
  ASSERT_EQ(status, 0) << slurp(log);
  const std::string d = slurp(dom);
  // The <body ...> tag's attributes (found by hand: std::regex trips GCC 12's
  // maybe-uninitialized warning in the sanitizer build).
  const std::size_t body = d.find("<body");
  ASSERT_NE(body, std::string::npos) << d.substr(0, 2000);
  const std::size_t body_end = d.find('>', body);
  ASSERT_NE(body_end, std::string::npos) << d.substr(0, 2000);
  const std::string attrs = d.substr(body + 5, body_end - body - 5);
  EXPECT_NE(attrs.find("data-media-checked=\"yes\""), std::string::npos) << attrs;
  EXPECT_NE(attrs.find("data-media-decoded=\"6\""), std::string::npos)
      << "animation, plot, 4 stills: " << attrs;
  EXPECT_NE(attrs.find("data-media-failed=\"0\""), std::string::npos) << attrs;
  // The browser counts the animation's frames where it has ImageDecoder (current Chromium does).
  EXPECT_NE(d.find("data-frames=\"12\""), std::string::npos) << "the browser did not see 12 frames";
  // The table made it into the DOM.
  EXPECT_EQ(count(d, "<tr>"), 5u);
  // No console output at all: errors (CSP violations, decode failures) are logged as CONSOLE.
  const std::string l = slurp(log);
  EXPECT_EQ(l.find(":CONSOLE"), std::string::npos) << l;
}

}  // namespace
