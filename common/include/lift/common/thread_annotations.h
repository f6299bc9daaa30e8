// Lock discipline the compiler checks: clang's thread-safety analysis
// (-Wthread-safety, the optional `-DLIFT_THREAD_SAFETY=ON` build with
// clang) reads these; other compilers see nothing.
//
//   Mutex mu_;
//   int depth_ GUARDED_BY(mu_);
//   void Drain() REQUIRES(mu_);
//   { MutexLock lock(mu_); ++depth_; }
//
// lift::Mutex is std::mutex with the capability attribute (libstdc++'s is
// not annotated); wait on it with std::condition_variable_any.
#pragma once

#include <mutex>

#if defined(__clang__)
#define LIFT_THREAD_ANNOTATION(x) __attribute__((x))
#else
#define LIFT_THREAD_ANNOTATION(x)
#endif

#define CAPABILITY(x) LIFT_THREAD_ANNOTATION(capability(x))
#define SCOPED_CAPABILITY LIFT_THREAD_ANNOTATION(scoped_lockable)
#define GUARDED_BY(x) LIFT_THREAD_ANNOTATION(guarded_by(x))
#define PT_GUARDED_BY(x) LIFT_THREAD_ANNOTATION(pt_guarded_by(x))
#define REQUIRES(...) LIFT_THREAD_ANNOTATION(requires_capability(__VA_ARGS__))
#define EXCLUDES(...) LIFT_THREAD_ANNOTATION(locks_excluded(__VA_ARGS__))
#define ACQUIRE(...) LIFT_THREAD_ANNOTATION(acquire_capability(__VA_ARGS__))
#define RELEASE(...) LIFT_THREAD_ANNOTATION(release_capability(__VA_ARGS__))
#define NO_THREAD_SAFETY_ANALYSIS LIFT_THREAD_ANNOTATION(no_thread_safety_analysis)

namespace lift {

class CAPABILITY("mutex") Mutex {
 public:
  void lock() ACQUIRE() { mu_.lock(); }
  void unlock() RELEASE() { mu_.unlock(); }
  bool try_lock() LIFT_THREAD_ANNOTATION(try_acquire_capability(true)) { return mu_.try_lock(); }

 private:
  std::mutex mu_;
};

// std::lock_guard for lift::Mutex, known to the analysis.
class SCOPED_CAPABILITY MutexLock {
 public:
  explicit MutexLock(Mutex& mu) ACQUIRE(mu) : mu_(mu) { mu_.lock(); }
  ~MutexLock() RELEASE() { mu_.unlock(); }
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;

 private:
  Mutex& mu_;
};

}  // namespace lift
