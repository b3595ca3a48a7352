// Output files that cannot be written are errors: exit 1 and one line "error: FILE: reason",
// for a full device (/dev/full: every write fails with ENOSPC) and for a path that cannot be
// created, in every command that writes files.
#include "cli_util.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace {

using cullkit::test::line_count;
using cullkit::test::run_cli;
using cullkit::test::TempDir;

// The error is stderr's last line and its only error line (bench prints a progress line per
// scene before it writes its outputs).
std::string error_line(const std::string& err) {
  if (err.empty() || err.back() != '\n') return "";
  const auto start = err.rfind('\n', err.size() - 2);
  const std::string last = err.substr(start == std::string::npos ? 0 : start + 1);
  const bool only = err.find("error: ") == err.size() - last.size();
  return only && last.rfind("error: ", 0) == 0 ? last : "";
}

// The commands with an output file, with FILE standing for the file.
std::vector<std::string> writers(const TempDir& dir) {
  std::string png = "'";  // appended, not "'" + ...: GCC 12 warns (-Wrestrict) on that form
  png += dir.file("ok.png");
  png += "'";
  return {
      "render gen:city:n=40 --size 64x48 --samples 1 --out FILE",
      "render gen:city:n=40 --size 64x48 --samples 1 --out " + png + " --stats FILE",
      "path gen:city:n=40 --out FILE",
      "bench gen:city:n=40 --frames 2 --structure bvh --size 48x32 --csv FILE",
      "bench gen:city:n=40 --frames 2 --structure bvh --size 48x32 --md FILE",
      "bench gen:city:n=40 --frames 2 --structure bvh --size 48x32 --plot FILE",
      "demo --scene gen:city:n=40 --size 64x48 --out FILE",
  };
}

std::string with_file(std::string cmd, const std::string& file) {
  return cmd.replace(cmd.find("FILE"), 4, "'" + file + "'");
}

TEST(CliOutputs, FullDeviceIsAnError) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  TempDir dir("outputs");
  for (const std::string& cmd : writers(dir)) {
    const auto r = run_cli(with_file(cmd, "/dev/full"), dir);
    EXPECT_EQ(r.code, 1) << cmd << ": " << r.err;
    EXPECT_EQ(error_line(r.err).rfind("error: /dev/full: ", 0), 0u) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << cmd << ": " << r.err;
  }
}

TEST(CliOutputs, UncreatablePathIsAnError) {
  TempDir dir("outputs");
  // A regular file used as a directory: fails for every user, root included (unlike chmod).
  const std::string blocker = dir.file("plain-file");
  { std::ofstream(blocker) << "x"; }
  const std::string file = blocker + "/out.any";
  for (const std::string& cmd : writers(dir)) {
    const auto r = run_cli(with_file(cmd, file), dir);
    EXPECT_EQ(r.code, 1) << cmd << ": " << r.err;
    EXPECT_EQ(error_line(r.err).rfind("error: " + file + ": ", 0), 0u) << cmd << ": " << r.err;
  }
  const auto r = run_cli(
      "bench gen:city:n=40 --frames 2 --structure bvh --size 48x32 --frames-out '" + blocker + "/frames'",
      dir);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(line_count(r.err), 1u) << "fails before the flight: " << r.err;
  EXPECT_NE(error_line(r.err), "") << r.err;
}

TEST(CliOutputs, WrittenFilesAreComplete) {
  TempDir dir("outputs");
  for (const std::string& cmd : writers(dir)) {
    const std::string file = dir.file("out.any");
    std::filesystem::remove(file);
    const auto r = run_cli(with_file(cmd, file), dir);
    ASSERT_EQ(r.code, 0) << cmd << ": " << r.err;
    EXPECT_GT(std::filesystem::file_size(file), 16u) << cmd;
  }
  // The PNG written through the checked path decodes fully.
  const std::string png = dir.file("full.png");
  ASSERT_EQ(run_cli("render gen:city:n=40 --size 80x60 --samples 1 --out '" + png + "'", dir).code, 0);
  EXPECT_EQ(cullkit::test::decode_png(png).width, 80);
}

}  // namespace
