#pragma once
// Runs a piece of a test in a child process with a capped address space, to show that a decoder
// refuses what an input claims before allocating it.

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <fstream>
#include <functional>
#include <new>

namespace terrascope {

// Runs `f` in a child whose address space is capped at 512 MB more than now; returns the
// child's exit code (f's), or 99 when it died of something (an allocation beyond the cap
// throws std::bad_alloc: exit 98; any other exception: 96).
inline int with_memory_cap(const std::function<int()>& f) {
  const pid_t child = ::fork();
  if (child == 0) {
    std::ifstream statm("/proc/self/statm");
    std::uint64_t pages = 0;
    statm >> pages;
    const rlim_t cap = pages * static_cast<rlim_t>(::sysconf(_SC_PAGESIZE)) + (rlim_t{512} << 20);
    const rlimit limit{cap, cap};
    if (::setrlimit(RLIMIT_AS, &limit) != 0) ::_exit(97);
    try {
      ::_exit(f());
    } catch (const std::bad_alloc&) {
      ::_exit(98);
    } catch (...) {  // nothing may leave the child (it would go on running the tests)
      ::_exit(96);
    }
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 99;
}

}  // namespace terrascope
