// Safe loading through the `cullkit` program: hostile files written at test time give a one-line
// error naming the problem and exit 1, in under 2 s and bounded memory (the child's max RSS,
// measured with getrusage in a forked process); the opt-in flags --allow-outside-uris and
// --no-memory-budget; scenes beyond the oracle's range refused by `rays`, `raster
// --compare-embree` and `validate` instead of an abort or a vacuous pass.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "cli_util.hpp"

namespace {

using cullkit::test::CliResult;
using cullkit::test::line_count;
using cullkit::test::run_cli;
using cullkit::test::TempDir;
using nlohmann::json;

void write(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

/// A unit cube ([-1, 1]^3, 12 triangles) with its buffer as `buffer_uri` (a data: URI when empty),
/// on one node with uniform `scale`.
std::string cube_gltf(double scale, const std::string& buffer_uri, std::vector<unsigned char>* bin_out) {
  std::vector<float> p;
  for (int i = 0; i < 8; ++i) {
    p.insert(p.end(), {(i & 1) ? 1.0f : -1.0f, (i & 2) ? 1.0f : -1.0f, (i & 4) ? 1.0f : -1.0f});
  }
  const std::uint16_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  std::vector<std::uint16_t> idx;
  for (const auto& q : quads) {
    for (const std::uint16_t k : {q[0], q[1], q[2], q[0], q[2], q[3]}) idx.push_back(k);
  }
  std::vector<unsigned char> bin(p.size() * 4 + idx.size() * 2);
  std::memcpy(bin.data(), p.data(), p.size() * 4);
  std::memcpy(bin.data() + p.size() * 4, idx.data(), idx.size() * 2);
  std::string uri = buffer_uri;
  if (uri.empty()) {
    static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    uri = "data:application/octet-stream;base64,";
    for (std::size_t i = 0; i < bin.size(); i += 3) {
      const std::uint32_t v = (std::uint32_t{bin[i]} << 16) | (i + 1 < bin.size() ? bin[i + 1] << 8 : 0) |
                              (i + 2 < bin.size() ? bin[i + 2] : 0);
      uri += t[(v >> 18) & 63];
      uri += t[(v >> 12) & 63];
      uri += i + 1 < bin.size() ? t[(v >> 6) & 63] : '=';
      uri += i + 2 < bin.size() ? t[v & 63] : '=';
    }
  }
  if (bin_out != nullptr) *bin_out = bin;
  const json doc = {
      {"asset", {{"version", "2.0"}}},
      {"buffers", {{{"byteLength", bin.size()}, {"uri", uri}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteLength", p.size() * 4}},
        {{"buffer", 0}, {"byteOffset", p.size() * 4}, {"byteLength", idx.size() * 2}}}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", 8},
         {"type", "VEC3"},
         {"min", {-1, -1, -1}},
         {"max", {1, 1, 1}}},
        {{"bufferView", 1}, {"componentType", 5123}, {"count", idx.size()}, {"type", "SCALAR"}}}},
      {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
      {"nodes", {{{"mesh", 0}, {"scale", {scale, scale, scale}}}}},
      {"scenes", {{{"nodes", {0}}}}},
      {"scene", 0}};
  return doc.dump();
}

/// Runs `cullkit ARGS` in a forked child and reports, with the result, its wall time and the
/// largest resident set of the processes it waited for (the shell and cullkit), in KiB.
struct Measured {
  CliResult result;
  double seconds{0.0};
  long max_rss_kib{0};
};

Measured run_measured(const std::string& args, const TempDir& dir) {
  const std::string rss_file = dir.file("rss.txt");
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    const CliResult r = run_cli(args, dir);
    struct rusage usage {};
    getrusage(RUSAGE_CHILDREN, &usage);
    std::ofstream(rss_file) << usage.ru_maxrss;
    _exit(r.code < 0 ? 255 : r.code);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  Measured m;
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  m.result.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (m.result.code == 255) m.result.code = -1;
  m.result.out = cullkit::test::slurp(dir.file("stdout.txt"));
  m.result.err = cullkit::test::slurp(dir.file("stderr.txt"));
  m.max_rss_kib = std::stol("0" + cullkit::test::slurp(rss_file));
  return m;
}

/// One line on stderr, "error: FILE: ...", containing every `parts`.
void expect_one_line_error(const CliResult& r, const std::vector<std::string>& parts) {
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(line_count(r.err), 1u) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  for (const std::string& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << p << " not in: " << r.err;
}

TEST(CliSafeLoading, BufferUrisOutsideTheFolderAreRefusedUnlessAllowed) {
  TempDir dir("cli-safe-uri");
  std::filesystem::create_directories(dir.path / "scene");
  std::vector<unsigned char> bin;
  const std::string gltf = cube_gltf(1.0, "../outside.bin", &bin);
  write(dir.file("outside.bin"), std::string(bin.begin(), bin.end()));
  write(dir.file("scene/up.gltf"), gltf);
  write(dir.file("scene/encoded.gltf"), cube_gltf(1.0, "..%2Foutside.bin", nullptr));
  write(dir.file("scene/passwd.gltf"),
        cube_gltf(1.0, "../../../../../../../../../../../etc/passwd", nullptr));
  write(dir.file("scene/absolute.gltf"), cube_gltf(1.0, dir.file("outside.bin"), nullptr));
  for (const char* name : {"up", "encoded", "passwd", "absolute"}) {
    const std::string file = dir.file(std::string("scene/") + name + ".gltf");
    const CliResult r = run_cli("info '" + file + "' --json", dir);
    expect_one_line_error(r, {file + ": buffers[0].uri: ", "--allow-outside-uris"});
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  // Trusted: the flag reads it, before or after the subcommand's arguments.
  for (const std::string& args :
       {"info '" + dir.file("scene/up.gltf") + "' --json --allow-outside-uris",
        "--allow-outside-uris info '" + dir.file("scene/absolute.gltf") + "' --json"}) {
    const CliResult r = run_cli(args, dir);
    ASSERT_EQ(r.code, 0) << args << ": " << r.err;
    EXPECT_EQ(json::parse(r.out)["scene_triangles"].get<int>(), 12);
  }
}

TEST(CliSafeLoading, HostileCountsFailFastInBoundedMemory) {
  TempDir dir("cli-safe-mem");
  // 256 bytes: a POSITION accessor without bufferView of 267M vertices (7.1 GB and 29 s before).
  const std::string positions =
      R"({"asset":{"version":"2.0"},"accessors":[{"componentType":5126,"count":267000000,"type":"VEC3",)"
      R"("min":[0,0,0],"max":[0,0,0]}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)"
      R"("nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0})";
  write(dir.file("positions.gltf"), positions);
  // EXT_mesh_gpu_instancing with 16M instances (6.4 GB and 40 s, exit 0 before).
  json inst = json::parse(cube_gltf(1.0, "", nullptr));
  inst["accessors"].push_back({{"componentType", 5126}, {"count", 16000000}, {"type", "VEC3"}});
  inst["nodes"][0]["extensions"] = {{"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", 2}}}}}};
  inst["extensionsUsed"] = {"EXT_mesh_gpu_instancing"};
  write(dir.file("instances.gltf"), inst.dump());
  // A 1 GiB data: URI (1.43 GB of base64; peaked at 6 GB before): written sparse, since the
  // loader refuses it from the file's size before reading any of it.
  write(dir.file("data_uri.gltf"), R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":1073741824,)"
                                   R"("uri":"data:application/octet-stream;base64,)");
  std::filesystem::resize_file(dir.file("data_uri.gltf"), 1431655879);
  const struct {
    const char* file;
    const char* path;
  } cases[] = {{"positions.gltf", "meshes[0].primitives[0].attributes.POSITION"},
               {"instances.gltf", "nodes[0].extensions.EXT_mesh_gpu_instancing"},
               {"data_uri.gltf", "data_uri.gltf: parsing the JSON"}};
  for (const auto& c : cases) {
    const Measured m = run_measured("info '" + dir.file(c.file) + "'", dir);
    expect_one_line_error(m.result, {c.path, "memory budget", "--no-memory-budget"});
    EXPECT_LT(m.seconds, 2.0) << c.file;
    // The program's own footprint (tens of MB, more under the sanitizers) and nothing the file
    // asked for: the refused requests were 3.2 GB, 4.3 GB and 2.9 GB.
    EXPECT_LT(m.max_rss_kib, 400 * 1024) << c.file;
    EXPECT_GT(m.max_rss_kib, 0) << c.file;
  }
}

TEST(CliSafeLoading, NonFiniteWorldBoundsAreRefused) {
  TempDir dir("cli-safe-world");
  json doc = json::parse(cube_gltf(1e20, "", nullptr));
  doc["nodes"] = {{{"children", {1}}, {"scale", {1e20, 1e20, 1e20}}},
                  {{"mesh", 0}, {"scale", {1e20, 1e20, 1e20}}}};
  write(dir.file("nested.gltf"), doc.dump());
  expect_one_line_error(run_cli("info '" + dir.file("nested.gltf") + "' --json", dir),
                        {"nodes[1]: the world transform is not finite"});
}

TEST(CliSafeLoading, ScenesBeyondTheOracleRangeAreRefusedNotAborted) {
  TempDir dir("cli-safe-oracle");
  for (const double scale : {1e13, 1e18, 1e20}) {
    const std::string file = dir.file("cube.gltf");
    write(file, cube_gltf(scale, "", nullptr));
    for (const std::string& cmd :
         {"rays '" + file + "' --count 200 --seed 1",
          "raster '" + file + "' --compare-embree --views 2 --size 32x24",
          "validate '" + file + "' --views 2 --seed 1 --size 32x24 --cull frustum"}) {
      const CliResult r = run_cli(cmd, dir);
      expect_one_line_error(r, {"outside the range the Embree oracle traces"});
      EXPECT_EQ(r.err.find("mismatch"), std::string::npos) << r.err;
    }
  }
  // At the limit everything runs and checks real hits.
  write(dir.file("cube.gltf"), cube_gltf(1e12, "", nullptr));
  const CliResult rays = run_cli("rays '" + dir.file("cube.gltf") + "' --count 400 --seed 1 --json", dir);
  ASSERT_EQ(rays.code, 0) << rays.err;
  const json j = json::parse(rays.out);
  EXPECT_EQ(j["mismatches"].get<int>(), 0);
  EXPECT_GT(j["hits"].get<int>(), 100);
}

}  // namespace
