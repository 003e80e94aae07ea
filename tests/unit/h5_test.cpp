// common/h5: a file that cannot be opened or created says why (HDF5 itself only says that it
// failed): absent, not HDF5, or locked by a writer such as a running logger_node.
#include "common/h5.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace fs = std::filesystem;
using gleb::h5::File;

namespace {

// The message of the error that f throws ("" if none).
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}
std::string OpenError(const std::string& path) {
  return ErrorOf([&] { File::Open(path); });
}
std::string CreateError(const std::string& path) {
  return ErrorOf([&] { File::Create(path); });
}

class H5Errors : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gleb_h5_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(H5Errors, MissingAndForeignFilesSaySo) {
  const std::string missing = Path("none.h5");
  EXPECT_NE(OpenError(missing).find("cannot open " + missing + ": No such file"), std::string::npos)
      << OpenError(missing);
  const std::string text = Path("text.h5");
  std::ofstream(text) << "not hdf5\n";
  EXPECT_NE(OpenError(text).find("not an HDF5 file"), std::string::npos) << OpenError(text);
}

TEST_F(H5Errors, AFileLockedByAWriterSaysSo) {
  const char* locking = std::getenv("HDF5_USE_FILE_LOCKING");
  if (locking && std::strcmp(locking, "FALSE") == 0) GTEST_SKIP() << "HDF5 file locking is off";
  const std::string path = Path("run.h5");
  File::Create(path).Close();
  EXPECT_EQ(OpenError(path), "");  // a closed file opens
  // Another open file description holds the lock a writer holds (HDF5 uses flock).
  const int fd = ::open(path.c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const std::string e = OpenError(path);
  EXPECT_NE(e.find("it is open for writing"), std::string::npos) << e;
  EXPECT_NE(e.find("wait for the run to end"), std::string::npos) << e;
  // A reader's shared lock stops a second writer.
  ASSERT_EQ(::flock(fd, LOCK_SH | LOCK_NB), 0);
  const std::string c = CreateError(path);
  EXPECT_NE(c.find("cannot create " + path + ": it is open in another process"), std::string::npos)
      << c;
  ::close(fd);
  EXPECT_EQ(OpenError(path), "");  // the lock is gone with its holder
}

}  // namespace
