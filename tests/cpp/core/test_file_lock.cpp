// The advisory lock of a run folder or a cache (file_lock.hpp): a second holder is refused with
// the first one's PID, and the lock goes with its holder while the lock file stays.
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "cgopt/core/file_lock.hpp"
#include "cgopt/core/file_writes.hpp"

#include "test_helpers.hpp"

using namespace cgopt;
namespace fs = std::filesystem;

TEST(FileLock, ASecondHolderIsRefusedWithTheFirstHoldersPid) {
  const fs::path dir = test_support::scratch_dir("file_lock", "second");
  const std::string path = (dir / "run.lock").string();
  auto first = std::make_unique<FileLock>(path, "the run folder " + dir.string());
  std::ifstream in(path);
  std::string word, pid;
  in >> word >> pid;
  EXPECT_EQ(word + " " + pid, "pid " + std::to_string(::getpid()));
  std::string message;
  try {
    FileLock second(path, "the run folder " + dir.string());
  } catch (const LockHeld& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("the run folder " + dir.string() + " is in use by another run (pid " +
                         std::to_string(::getpid()) + " on "),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("lock file " + path), std::string::npos) << message;
  first.reset();  // released with its holder; the file stays (see file_lock.hpp)
  EXPECT_TRUE(fs::exists(path));
  EXPECT_NO_THROW(FileLock again(path, "the run folder"));
}

TEST(FileLock, ALockFileThatCannotBeCreatedNamesTheReason) {
  const fs::path dir = test_support::scratch_dir("file_lock", "missing");
  std::string message;
  try {
    FileLock lock((dir / "no" / "run.lock").string(), "the run folder");
  } catch (const FileWriteError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("No such file or directory"), std::string::npos) << message;
}
