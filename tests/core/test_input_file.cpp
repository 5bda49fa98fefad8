// Input files read safely: a FIFO, a folder or an oversized file is refused at once, naming it.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "cosim/core/errors.hpp"
#include "cosim/core/input_file.hpp"
#include "cosim/core/scene.hpp"
#include "input_error.hpp"

namespace cosim {
namespace {

namespace fs = std::filesystem;

class InputFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("cosim-input-file-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const char* name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(InputFile, ARegularSceneIsRead) {
  std::ofstream(path("a.toml")) << "name = \"a\"\n";
  EXPECT_EQ(Scene::from_file(path("a.toml")).root().string("name"), "a");
}

TEST_F(InputFile, AFifoAFolderAndAMissingFileAreRefusedNamingThem) {
  ASSERT_EQ(::mkfifo(path("fifo.toml").c_str(), 0600), 0);
  // A FIFO would block on open: refused before it is opened.
  const std::string fifo = testing::input_error_of([&] { Scene::from_file(path("fifo.toml")); });
  EXPECT_NE(fifo.find("fifo.toml: the scene file is not a regular file"), std::string::npos)
      << fifo;
  const std::string folder = testing::input_error_of([&] { Scene::from_file(dir_.string()); });
  EXPECT_NE(folder.find("not a regular file (a folder)"), std::string::npos) << folder;
  const std::string missing =
      testing::input_error_of([&] { Scene::from_file(path("missing.toml")); });
  EXPECT_NE(missing.find("missing.toml: cannot open the scene file"), std::string::npos) << missing;
  EXPECT_NE(
      testing::input_error_of([&] { Scene::from_file("/dev/zero"); }).find("not a regular file"),
      std::string::npos);
}

TEST_F(InputFile, AFileOverTheLimitIsRefusedWithItsSize) {
  // A sparse file just over the scene limit: refused from its size, not read.
  { std::ofstream(path("big.toml")) << ""; }
  fs::resize_file(path("big.toml"), Scene::max_scene_bytes + 1);
  const std::string big = testing::input_error_of([&] { Scene::from_file(path("big.toml")); });
  EXPECT_NE(
      big.find("big.toml: the scene file is 16,777,217 bytes, more than the 16,777,216 allowed"),
      std::string::npos)
      << big;
  std::ofstream(path("small")) << "12345";
  EXPECT_EQ(check_input_file(path("small"), 5, "key"), 5u);
  EXPECT_NE(testing::input_error_of([&] {
              check_input_file(path("small"), 4, "key");
            }).find("is 5 bytes, more than the 4 allowed"),
            std::string::npos);
}

}  // namespace
}  // namespace cosim
