// Preloaded (LD_PRELOAD) into semfuse by the tests of Ctrl-C while a run
// writes its outputs: right after the Nth rename whose target's file name
// is $INTERRUPT_ON_RENAME (N = $INTERRUPT_ON_RENAME_COUNT, default 1), the
// process gets SIGINT twice, as from a user who pressed Ctrl-C twice at
// that moment. rename, renameat and renameat2 are all watched.
#include <dlfcn.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>

#include <atomic>
#include <cstdlib>
#include <cstring>

namespace {

std::atomic<int> seen{0};

void after_rename(int result, const char* to) {
  const char* watched = std::getenv("INTERRUPT_ON_RENAME");
  if (result != 0 || !watched || !to) return;
  const char* slash = std::strrchr(to, '/');
  if (std::strcmp(slash ? slash + 1 : to, watched) != 0) return;
  const char* count = std::getenv("INTERRUPT_ON_RENAME_COUNT");
  if (seen.fetch_add(1) + 1 != (count ? std::atoi(count) : 1)) return;
  raise(SIGINT);
  raise(SIGINT);
}

template <typename F>
F next(const char* name) {
  return reinterpret_cast<F>(dlsym(RTLD_NEXT, name));
}

}  // namespace

extern "C" int rename(const char* from, const char* to) {
  static const auto real = next<int (*)(const char*, const char*)>("rename");
  const int result = real(from, to);
  after_rename(result, to);
  return result;
}

extern "C" int renameat(int from_dir, const char* from, int to_dir, const char* to) {
  static const auto real = next<int (*)(int, const char*, int, const char*)>("renameat");
  const int result = real(from_dir, from, to_dir, to);
  after_rename(result, to);
  return result;
}

extern "C" int renameat2(int from_dir, const char* from, int to_dir, const char* to, unsigned int flags) {
  static const auto real = next<int (*)(int, const char*, int, const char*, unsigned int)>("renameat2");
  const int result = real(from_dir, from, to_dir, to, flags);
  after_rename(result, to);
  return result;
}
