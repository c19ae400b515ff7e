// SPDX-License-Identifier: Apache-2.0
// Test build only (anc_rtcheck): counts allocations and lock operations made
// on a thread while it is inside the real-time part of an audio callback.
//
// The executable's own malloc family interposes glibc's (and so catches
// operator new, libstdc++ and any library called from the callback);
// pthread_mutex_lock/trylock and pthread_cond_wait of our objects are
// wrapped with -Wl,--wrap. DuplexStream's callback brackets its body with
// platform::rt_enter/rt_exit, which the hooks here mark. At exit the counts
// are printed and any violation turns the exit status into 70.
// ANC_RTCHECK_SELFTEST=1 makes every callback allocate once, to prove that
// the check can fail.
#include <pthread.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "anc/platform/rt_check.hpp"
#include "commands.hpp"

extern "C" {
void* __libc_malloc(size_t);
void __libc_free(void*);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
int __real_pthread_mutex_lock(pthread_mutex_t*);
int __real_pthread_mutex_trylock(pthread_mutex_t*);
int __real_pthread_cond_wait(pthread_cond_t*, pthread_mutex_t*);
}

namespace {

thread_local int rt_depth = 0;
std::atomic<unsigned long> allocations{0}, frees{0}, locks{0}, callbacks{0};
bool selftest = false;

inline void count(std::atomic<unsigned long>& c) {
  if (rt_depth > 0) c.fetch_add(1, std::memory_order_relaxed);
}

void enter() noexcept {
  ++rt_depth;
  callbacks.fetch_add(1, std::memory_order_relaxed);
  if (selftest) {
    void* volatile p = std::malloc(16);
    std::free(p);
  }
}
void exit_rt() noexcept { --rt_depth; }

void report() {
  const unsigned long a = allocations.load(), f = frees.load(), l = locks.load(), c = callbacks.load();
  std::fprintf(stderr, "rt-check: %lu callbacks checked: %lu allocations, %lu frees, %lu lock operations\n", c, a, f,
               l);
  if (a || f || l) {
    std::fprintf(stderr, "rt-check: FAILED: the real-time callback allocated or locked\n");
    std::fflush(stderr);
    _exit(70);
  }
}

struct Install {
  Install() {
    const char* s = std::getenv("ANC_RTCHECK_SELFTEST");
    selftest = s && std::strcmp(s, "1") == 0;
    anc::platform::rt_hooks.enter = &enter;
    anc::platform::rt_hooks.exit = &exit_rt;
    std::atexit(&report);
  }
} install;

}  // namespace

extern "C" {
void* malloc(size_t n) {
  count(allocations);
  return __libc_malloc(n);
}
void free(void* p) {
  if (p) count(frees);
  __libc_free(p);
}
void* calloc(size_t a, size_t b) {
  count(allocations);
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  count(allocations);
  return __libc_realloc(p, n);
}
void* memalign(size_t a, size_t n) {
  count(allocations);
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  count(allocations);
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  count(allocations);
  void* p = __libc_memalign(a, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
int __wrap_pthread_mutex_lock(pthread_mutex_t* m) {
  count(locks);
  return __real_pthread_mutex_lock(m);
}
int __wrap_pthread_mutex_trylock(pthread_mutex_t* m) {
  count(locks);
  return __real_pthread_mutex_trylock(m);
}
int __wrap_pthread_cond_wait(pthread_cond_t* c, pthread_mutex_t* m) {
  count(locks);
  return __real_pthread_cond_wait(c, m);
}
}

// The checked build of the tool: the same subcommands, with the hooks above.
int main(int argc, char** argv) { return anc::cli::run(argc, argv); }
