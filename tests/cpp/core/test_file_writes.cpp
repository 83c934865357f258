// Files written through unique temporary names (file_writes.hpp): a failed write removes its
// temporary file and names the system's reason; the free space a save needs is checked first;
// temporary files of killed processes are removed. Write failures are real ones: a file-size limit
// (RLIMIT_FSIZE, `ulimit -f`) makes write() fail with EFBIG ("File too large"), as a full disk
// makes it fail with ENOSPC.
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include "cgopt/core/file_writes.hpp"
#include "cgopt/mdp/build_checkpoint.hpp"
#include "cgopt/mdp/transitions.hpp"

#include "test_helpers.hpp"

using namespace cgopt;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) { return test_support::scratch_dir("file_writes", name); }

/// While alive, files of this process cannot grow beyond `bytes` (write() fails with EFBIG).
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);  // else the signal kills the process
    rlimit r = saved_;
    r.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &r);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit saved_{};
  void (*old_handler_)(int) = nullptr;
};

/// The names in `dir` that look like temporary files ("<name>.tmp.<pid>.<hex>").
std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) out.push_back(e.path().filename());
  return out;
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string write_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

Transitions some_transitions(std::int64_t nodes, int actions) {
  Transitions T;
  T.resize(nodes, actions);
  T.identity = "test identity";
  for (std::int64_t r = 0; r < T.num_rows(); ++r) T.reward[r] = 0.25 * static_cast<double>(r % 7);
  return T;
}
}  // namespace

TEST(FileWrites, AFailedWriteRemovesItsTemporaryFileAndNamesTheSystemsReason) {
  const fs::path dir = scratch("failed_write"), file = dir / "summary.json";
  write_file_atomically(file.string(), "old contents\n");
  std::string message;
  {
    FileSizeLimit limit(64 * 1024);
    message = write_error([&] { write_file_atomically(file.string(), std::string(1 << 20, 'x')); });
  }
  EXPECT_NE(message.find("cannot write " + file.string() + ": File too large"), std::string::npos) << message;
  EXPECT_NE(message.find("was removed"), std::string::npos) << message;
  EXPECT_TRUE(temporaries(dir).empty());
  EXPECT_EQ(read(file), "old contents\n");  // the old file is still whole
  // A folder that does not exist: the system's reason, and nothing is created.
  message = write_error([&] { write_file_atomically((dir / "missing" / "f").string(), "x"); });
  EXPECT_NE(message.find("No such file or directory"), std::string::npos) << message;
}

TEST(FileWrites, TransitionsSaveLeavesNoTemporaryFileOnAFailedWrite) {
  const fs::path dir = scratch("transitions_save");
  const Transitions T = some_transitions(2000, 4);  // 392 kB
  std::string message;
  {
    FileSizeLimit limit(64 * 1024);
    try {
      T.save((dir / "t.trn").string());
    } catch (const TransitionsFileError& e) {
      message = e.what();
    }
  }
  EXPECT_NE(message.find("File too large"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "t.trn"));
  EXPECT_TRUE(temporaries(dir).empty());
  T.save((dir / "t.trn").string());  // without the limit it is written, and reads back
  EXPECT_EQ(Transitions::load((dir / "t.trn").string()).reward, T.reward);
  EXPECT_EQ(fs::file_size(dir / "t.trn"), T.file_bytes());
}

TEST(FileWrites, ASaveOntoAFolderIsRefusedWithoutATemporaryFile) {
  const fs::path dir = scratch("onto_folder");
  fs::create_directories(dir / "transitions.trn");
  const Transitions T = some_transitions(16, 2);
  std::string message;
  try {
    T.save((dir / "transitions.trn").string());
  } catch (const TransitionsFileError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("it is a folder"), std::string::npos) << message;
  EXPECT_TRUE(temporaries(dir).empty());
  EXPECT_TRUE(fs::is_empty(dir / "transitions.trn"));
}

TEST(FileWrites, TwoWritersOfOneFileUseTheirOwnTemporaryFiles) {
  const fs::path dir = scratch("two_writers"), file = dir / "config.resolved.ini";
  AtomicFile a(file.string()), b(file.string());
  EXPECT_NE(a.temporary_path(), b.temporary_path());
  EXPECT_NE(a.temporary_path().find(".tmp." + std::to_string(::getpid()) + "."), std::string::npos);
  a.write("from a\n", 7);
  b.write("from b\n", 7);
  a.commit();
  EXPECT_EQ(read(file), "from a\n");
  b.commit();  // a's rename did not take b's temporary file away
  EXPECT_EQ(read(file), "from b\n");
  EXPECT_TRUE(temporaries(dir).empty());
}

TEST(FileWrites, AFailedCheckpointAppendCutsThePartialRecordAndNamesTheReason) {
  const fs::path dir = scratch("checkpoint_append"), path = dir / "t.partial";
  Transitions T = some_transitions(64, 3);
  std::vector<std::uint8_t> done;
  std::string message;
  std::uintmax_t before = 0;
  {
    BuildCheckpoint c(path.string(), T, done, message);
    c.append(T, 0, 16);
    before = fs::file_size(path);
    FileSizeLimit limit(before + 100);  // the next record (16 nodes x 3 rows) does not fit
    try {
      c.append(T, 16, 16);
      message.clear();
    } catch (const TransitionsFileError& e) {
      message = e.what();
    }
  }
  EXPECT_NE(message.find("File too large"), std::string::npos) << message;
  EXPECT_NE(message.find("partial record was removed"), std::string::npos) << message;
  EXPECT_EQ(fs::file_size(path), before);
  // The checkpoint resumes the whole record before it, and finds nothing damaged.
  Transitions again = some_transitions(64, 3);
  BuildCheckpoint reopened(path.string(), again, done, message);
  EXPECT_NE(message.find("resuming with 16 of 64 nodes done (1 records)"), std::string::npos) << message;
  EXPECT_EQ(message.find("discarded"), std::string::npos) << message;
}

TEST(FileWrites, FreeSpaceIsCheckedNamingWhatIsNeededAndWhatIsFree) {
  const fs::path dir = scratch("free_space");
  const std::int64_t free = free_bytes(dir.string());
  ASSERT_GT(free, 0);
  require_free_space(dir.string(), 1000, "a small file");  // fits: no throw
  std::string message = write_error([&] {
    require_free_space(dir.string(), static_cast<std::uint64_t>(free) + 1000000000000ull,
                       "the transitions cache");
  });
  EXPECT_NE(message.find("the transitions cache needs 1"), std::string::npos) << message;
  EXPECT_NE(message.find("TB on " + dir.string() + ", but only "), std::string::npos) << message;
  EXPECT_NE(message.find("are free there (No space left on device)"), std::string::npos) << message;
}

TEST(FileWrites, TemporaryFilesOfProcessesThatAreGoneAreRemoved) {
  const fs::path dir = scratch("stale");
  const std::string mine = "value.npy.tmp." + std::to_string(::getpid()) + ".0123abcd";
  const std::vector<std::string> names = {"transitions.trn.tmp.999999999.0123abcd", mine, "notes.tmp",
                                          "a.tmp.12x.0123abcd"};
  for (const std::string& n : names) std::ofstream(dir / n) << "x";
  EXPECT_EQ(remove_stale_temporaries(dir.string(), "value.npy"), 0);  // only names with that prefix
  EXPECT_EQ(remove_stale_temporaries(dir.string()), 1);               // pid 999999999 is no process
  EXPECT_FALSE(fs::exists(dir / names[0]));
  for (std::size_t i = 1; i < names.size(); ++i) EXPECT_TRUE(fs::exists(dir / names[i])) << names[i];
}
