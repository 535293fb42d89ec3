// OutputFolder (host/runtime/output_folder.h): an output folder published
// whole or not at all. Opening checks and locks OUT before any work;
// publishing replaces the set, removes what the run did not write, puts the
// last word last; a process killed at any step leaves the last word
// truthful; Ctrl-C during the step takes effect after it; a run that does
// not publish leaves OUT as it was. No GPU.
//
// rename(2) and remove(3) are interposed here (this executable's own
// definitions come before the C library's, for libstdc++'s calls too), so a
// forked child can be stopped, or sent Ctrl-C, right after any step.
#include <gtest/gtest.h>

#include <dlfcn.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>

#include "host/cli/interrupt.h"
#include "host/runtime/folder_lock.h"
#include "host/runtime/output_folder.h"

namespace {

// Steps (renames and removals) counted from when a test arms them; after
// the Nth the process exits as if killed, or gets SIGINT twice.
std::atomic<int> steps{0};
std::atomic<int> exit_after_step{-1};
std::atomic<int> interrupt_after_step{-1};
constexpr int kKilledStatus = 99;

void after_step() {
  const int n = steps.fetch_add(1) + 1;
  if (n == exit_after_step.load()) _exit(kKilledStatus);  // no destructors, like SIGKILL
  if (n == interrupt_after_step.load()) {
    raise(SIGINT);
    raise(SIGINT);
  }
}

}  // namespace

extern "C" int rename(const char* from, const char* to) {
  static const auto real = reinterpret_cast<int (*)(const char*, const char*)>(dlsym(RTLD_NEXT, "rename"));
  const int result = real(from, to);
  after_step();
  return result;
}

extern "C" int remove(const char* path) {
  static const auto real = reinterpret_cast<int (*)(const char*)>(dlsym(RTLD_NEXT, "remove"));
  const int result = real(path);
  after_step();
  return result;
}

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;
using host::OutputFolder;
using host::OutputSet;

void write(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every entry under `dir`, relative path -> contents ("/" for a folder).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> entries;
  if (!fs::exists(dir)) return entries;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    entries[fs::relative(e.path(), dir).string()] = e.is_directory() ? "/" : read(e.path());
  }
  return entries;
}

// Files a.txt and b.txt, the folder sub/, report.json last.
OutputSet test_set() { return {"semfuse test", {{"a.txt"}, {"b.txt"}, {"sub", true}, {"report.json"}}}; }

class OutputFolderTest : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("semfuse-test-output-folder-" + std::string(testing::UnitTest::GetInstance()->current_test_info()->name()) +
            "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    out_ = dir_ / "out";
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir_, ec);
  }
  // An earlier run's complete set, and a file of the user's.
  void write_old_run() {
    write(out_ / "a.txt", "old a");
    write(out_ / "b.txt", "old b");
    write(out_ / "sub" / "x", "old x");
    write(out_ / "report.json", "old");
    write(out_ / "notes.txt", "the user's");
  }
  // The new run's files, staged: a.txt, sub/y and report.json, no b.txt.
  static void stage_new_run(const OutputFolder& folder) {
    write(folder.staged("a.txt"), "new a");
    write(folder.staged("sub") / "y", "new y");
    write(folder.staged("report.json"), "new");
  }
  void expect_new_run() {
    EXPECT_EQ(read(out_ / "a.txt"), "new a");
    EXPECT_FALSE(fs::exists(out_ / "b.txt")) << "an entry the new run did not write is left";
    EXPECT_EQ(read(out_ / "sub" / "y"), "new y");
    EXPECT_FALSE(fs::exists(out_ / "sub" / "x")) << "a folder entry was merged, not replaced";
    EXPECT_EQ(read(out_ / "report.json"), "new");
    EXPECT_EQ(read(out_ / "notes.txt"), "the user's");
    EXPECT_FALSE(fs::exists(out_ / host::kStagingFolderName));
  }

  // Runs `child` in a forked process (which must end with _exit) and
  // returns its wait status.
  static int in_child(const std::function<void()>& child) {
    std::fflush(nullptr);
    const pid_t pid = fork();
    if (pid == 0) {
      try {
        child();
      } catch (const std::exception& e) {
        std::fprintf(stderr, "child: %s\n", e.what());
      }
      _exit(2);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    return status;
  }

  fs::path dir_, out_;
};

TEST_F(OutputFolderTest, PublishesTheSetAndRemovesWhatTheRunDidNotWrite) {
  write_old_run();
  {
    OutputFolder folder(out_, test_set());
    EXPECT_EQ(folder.staging(), out_ / ".semfuse-staging");
    EXPECT_EQ(folder.staged("a.txt"), folder.staging() / "a.txt");
    EXPECT_THROW(folder.staged("notes.txt"), std::logic_error);
    stage_new_run(folder);
    EXPECT_EQ(read(out_ / "report.json"), "old") << "nothing is in place before publish()";
    EXPECT_TRUE(folder.publish());
    EXPECT_THROW(folder.publish(), std::logic_error);
  }
  expect_new_run();
}

TEST_F(OutputFolderTest, ARunThatDoesNotPublishLeavesOutAsItWas) {
  write_old_run();
  const auto before = snapshot(out_);
  {
    OutputFolder folder(out_, test_set());
    stage_new_run(folder);
  }
  EXPECT_EQ(snapshot(out_), before);
  {
    OutputFolder folder(out_, test_set());
    stage_new_run(folder);
    EXPECT_FALSE(folder.publish([] { return true; })) << "a Ctrl-C before publishing publishes nothing";
  }
  EXPECT_EQ(snapshot(out_), before);
  // A folder it created goes again (parents stay: they are not locked).
  const fs::path nested = dir_ / "new" / "deeper" / "out";
  {
    OutputFolder folder(nested, test_set());
    EXPECT_TRUE(fs::is_directory(nested));
    stage_new_run(folder);
  }
  EXPECT_FALSE(fs::exists(nested));
  EXPECT_TRUE(fs::is_empty(dir_ / "new" / "deeper"));
}

TEST_F(OutputFolderTest, ASecondRunFailsAtOnceNamingTheFolder) {
  write_old_run();
  {
    OutputFolder first(out_, test_set());
    try {
      OutputFolder second(out_, test_set());
      ADD_FAILURE() << "two runs opened one folder";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), out_.string() +
                                           ": in use by another semfuse run (the folder is locked); wait for it to "
                                           "end or choose another folder");
    }
    // A reader is kept out too.
    EXPECT_THROW(host::FolderLock(out_, host::FolderLock::Mode::shared), std::runtime_error);
    stage_new_run(first);
    EXPECT_TRUE(first.publish());
  }
  expect_new_run();
  // Readers share; a writer waits for none of them but is refused.
  {
    const host::FolderLock reader(out_, host::FolderLock::Mode::shared);
    const host::FolderLock another(out_, host::FolderLock::Mode::shared);
    EXPECT_THROW(OutputFolder(out_, test_set()), std::runtime_error);
  }
  EXPECT_NO_THROW(OutputFolder(out_, test_set()));
}

TEST_F(OutputFolderTest, RefusesBeforeAnyWorkWhatItCannotWrite) {
  write_old_run();
  auto expect_refused = [&](const fs::path& out, const std::string& message) {
    const auto before = snapshot(dir_);
    try {
      OutputFolder folder(out, test_set());
      ADD_FAILURE() << out << " opened";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()).substr(0, message.size()), message);
    }
    EXPECT_EQ(snapshot(dir_), before);
  };
  // An entry of the wrong kind, either way.
  fs::remove(out_ / "a.txt");
  fs::create_directory(out_ / "a.txt");
  expect_refused(out_, (out_ / "a.txt").string() +
                           ": a folder, where semfuse test writes a file of that name; move it away or choose another "
                           "output folder");
  fs::remove(out_ / "a.txt");
  fs::remove_all(out_ / "sub");
  write(out_ / "sub", "a file");
  expect_refused(out_, (out_ / "sub").string() + ": a file, where semfuse test writes a folder of that name");
  // OUT a file, or under one.
  write(dir_ / "file", "x");
  expect_refused(dir_ / "file", (dir_ / "file").string() + ": not a folder");
  expect_refused(dir_ / "file" / "out", (dir_ / "file" / "out").string() + ": cannot create the folder: ");
}

TEST_F(OutputFolderTest, RefusesAReadOnlyFolder) {
  if (geteuid() == 0) GTEST_SKIP() << "root writes into read-only folders (ctest publish.read_only mounts one)";
  fs::create_directories(out_);
  fs::permissions(out_, fs::perms::owner_read | fs::perms::owner_exec);
  try {
    OutputFolder folder(out_, test_set());
    ADD_FAILURE() << "opened a read-only folder";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), out_.string() + ": cannot write in the folder: Permission denied");
  }
  EXPECT_TRUE(fs::is_empty(out_));
}

TEST_F(OutputFolderTest, RemovesWhatAKilledRunLeft) {
  write_old_run();
  write(out_ / ".semfuse-staging" / "a.txt", "half");
  write(out_ / ".semfuse-staging" / "sub" / "y", "half");
  {
    OutputFolder folder(out_, test_set());
    EXPECT_TRUE(fs::is_empty(folder.staging()));
  }
  EXPECT_FALSE(fs::exists(out_ / ".semfuse-staging"));
  EXPECT_EQ(read(out_ / "a.txt"), "old a");
}

TEST_F(OutputFolderTest, RefusesToPublishAStageWithoutItsLastWordOrWithForeignEntries) {
  write_old_run();
  const auto before = snapshot(out_);
  {
    OutputFolder folder(out_, test_set());
    write(folder.staged("a.txt"), "new a");
    EXPECT_THROW(folder.publish(), std::logic_error);
  }
  EXPECT_EQ(snapshot(out_), before);
  {
    OutputFolder folder(out_, test_set());
    stage_new_run(folder);
    write(folder.staging() / "stray.txt", "?");
    EXPECT_THROW(folder.publish(), std::logic_error);
  }
  EXPECT_EQ(snapshot(out_), before);
}

// The guarantee: whatever step the process is killed after, report.json is
// either the old run's with every entry old, the new run's with every entry
// new, or absent; the user's file stays; the next run clears what is left.
TEST_F(OutputFolderTest, AKillAfterAnyStepLeavesTheLastWordTruthful) {
  int killed = 0, incomplete = 0;
  for (int step = 1; step < 50; ++step) {
    fs::remove_all(out_);
    write_old_run();
    const int status = in_child([&] {
      OutputFolder folder(out_, test_set());
      stage_new_run(folder);
      steps = 0;
      exit_after_step = step;
      folder.publish();
      _exit(0);
    });
    ASSERT_TRUE(WIFEXITED(status)) << "step " << step;
    ASSERT_TRUE(WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == kKilledStatus) << "step " << step;
    EXPECT_EQ(read(out_ / "notes.txt"), "the user's") << "step " << step;
    if (fs::exists(out_ / "report.json")) {
      if (read(out_ / "report.json") == "new") {
        EXPECT_EQ(read(out_ / "a.txt"), "new a") << "step " << step;
        EXPECT_FALSE(fs::exists(out_ / "b.txt")) << "step " << step;
        EXPECT_EQ(snapshot(out_ / "sub"), (std::map<std::string, std::string>{{"y", "new y"}})) << "step " << step;
      } else {
        EXPECT_EQ(read(out_ / "report.json"), "old") << "step " << step;
        EXPECT_EQ(read(out_ / "a.txt"), "old a") << "step " << step;
        EXPECT_EQ(read(out_ / "b.txt"), "old b") << "step " << step;
        EXPECT_EQ(snapshot(out_ / "sub"), (std::map<std::string, std::string>{{"x", "old x"}})) << "step " << step;
      }
    } else {
      ++incomplete;
    }
    // The next run starts clean.
    {
      OutputFolder next(out_, test_set());
      EXPECT_TRUE(fs::is_empty(next.staging())) << "step " << step;
    }
    EXPECT_FALSE(fs::exists(out_ / ".semfuse-staging")) << "step " << step;
    if (WEXITSTATUS(status) == 0) {
      expect_new_run();
      break;
    }
    ++killed;
  }
  // report.json removed, b.txt removed, sub/ moved aside, a.txt, sub/,
  // report.json renamed, then the staging folder's removals.
  EXPECT_GE(killed, 6);
  EXPECT_EQ(incomplete, 5) << "report.json is absent from its removal to its rename, five steps";
}

// A second Ctrl-C during the publish step (both arrive after its first
// rename) takes effect once the step is done: the process ends with 130
// and OUT holds the new run, whole.
TEST_F(OutputFolderTest, CtrlCDuringPublishingTakesEffectAfterIt) {
  write_old_run();
  const int status = in_child([&] {
    host::install_interrupt_handler();
    OutputFolder folder(out_, test_set());
    stage_new_run(folder);
    steps = 0;
    interrupt_after_step = 2;
    folder.publish();
    _exit(0);
  });
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  expect_new_run();

  // With no handler the signal's default action, death, waits as well.
  fs::remove_all(out_);
  write_old_run();
  const int killed = in_child([&] {
    signal(SIGINT, SIG_DFL);
    OutputFolder folder(out_, test_set());
    stage_new_run(folder);
    steps = 0;
    interrupt_after_step = 2;
    folder.publish();
    _exit(0);
  });
  ASSERT_TRUE(WIFSIGNALED(killed));
  EXPECT_EQ(WTERMSIG(killed), SIGINT);
  expect_new_run();
}

}  // namespace
}  // namespace semfuse::test
