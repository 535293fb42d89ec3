// Class sets: the built-in ScanNet-20 and NYU40 sets, user files, and one
// clear error for a bad file.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "host/scan/scan_source.h"
#include "host/semantics/class_set.h"

namespace semfuse::host {
namespace {

namespace fs = std::filesystem;

fs::path write_temp(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("semfuse-classes-" + std::to_string(::getpid()) + "-" + name);
  std::ofstream(p) << text;
  return p;
}

TEST(ClassSet, BuiltInSets) {
  const ClassSet s20 = ClassSet::scannet20();
  ASSERT_EQ(s20.size(), 20u);
  EXPECT_EQ(s20[0].id, 1);
  EXPECT_EQ(s20[0].name, "wall");
  EXPECT_EQ(s20[19].id, 39);
  EXPECT_EQ(s20.index_of(24), 14u);
  EXPECT_FALSE(s20.index_of(22).has_value());  // ceiling is not a benchmark class
  const ClassSet n40 = ClassSet::nyu40();
  ASSERT_EQ(n40.size(), 40u);
  EXPECT_EQ(n40.index_of(40), 39u);
  EXPECT_EQ(ClassSet::parse("nyu40").size(), 40u);
}

TEST(ClassSet, UserFileUpToSixtyFourClasses) {
  std::string text = "# id name r g b\n\n";
  for (int i = 0; i < 64; ++i) text += std::to_string(100 + i) + " class_" + std::to_string(i) + " 1 2 3\n";
  const ClassSet set = ClassSet::parse(write_temp("64.txt", text).string());
  ASSERT_EQ(set.size(), 64u);
  EXPECT_EQ(set[63].id, 163);
  EXPECT_EQ(set[63].name, "class_63");
  EXPECT_EQ(set[63].color[2], 3);
}

TEST(ClassSet, BadFilesNameFileAndLine) {
  const auto message = [](const std::string& name, const std::string& text) {
    const fs::path p = write_temp(name, text);
    try {
      ClassSet::from_file(p);
    } catch (const ScanError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("short.txt", "1 wall 1 2\n").find("short.txt:1: expected"), std::string::npos);
  EXPECT_NE(message("colour.txt", "1 wall 1 2 300\n").find("colour.txt:1: id must be"), std::string::npos);
  EXPECT_NE(message("twice.txt", "1 a 1 2 3\n1 b 1 2 3\n").find("lists id 1 twice"), std::string::npos);
  EXPECT_NE(message("empty.txt", "# nothing\n").find("is empty"), std::string::npos);
  std::string many;
  for (int i = 0; i < 65; ++i) many += std::to_string(i) + " c 0 0 0\n";
  EXPECT_NE(message("many.txt", many).find("at most 64"), std::string::npos);
  EXPECT_NE(message("missing.txt", "").find("is empty"), std::string::npos);
  EXPECT_THROW(ClassSet::from_file("/nonexistent/classes.txt"), ScanError);
}

}  // namespace
}  // namespace semfuse::host
