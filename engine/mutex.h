// Mutex, MutexLock and CondVar: std::mutex and std::condition_variable with clang's
// thread-safety attributes (engine/thread_annotations.h), so that state declared
// CELLAR_GUARDED_BY(mu_) is checked by the compiler, as LevelDB's port::Mutex is.
//
// Thread safety: a Mutex and a CondVar are shared between threads; a MutexLock belongs to the
// thread that made it.
#pragma once

#include <condition_variable>
#include <mutex>

#include "engine/thread_annotations.h"

namespace cellar {

class CELLAR_CAPABILITY("mutex") Mutex {
 public:
  Mutex() = default;
  Mutex(const Mutex&) = delete;
  Mutex& operator=(const Mutex&) = delete;

  void Lock() CELLAR_ACQUIRE() { mu_.lock(); }
  void Unlock() CELLAR_RELEASE() { mu_.unlock(); }

 private:
  friend class CondVar;
  std::mutex mu_;
};

// Holds `mu` from construction to destruction.
class CELLAR_SCOPED_CAPABILITY MutexLock {
 public:
  explicit MutexLock(Mutex* mu) CELLAR_ACQUIRE(mu) : mu_(mu) { mu_->Lock(); }
  ~MutexLock() CELLAR_RELEASE() { mu_->Unlock(); }
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;

 private:
  Mutex* const mu_;
};

// A condition variable; each wait names the Mutex it releases, so that clang checks the caller
// holds it.
class CondVar {
 public:
  CondVar() = default;
  CondVar(const CondVar&) = delete;
  CondVar& operator=(const CondVar&) = delete;

  // Releases `mu`, waits for a signal (or wakes spuriously: callers wait in a loop on their
  // condition) and takes `mu` again. REQUIRES: the calling thread holds `mu`.
  void Wait(Mutex* mu) CELLAR_REQUIRES(mu) {
    std::unique_lock<std::mutex> lock(mu->mu_, std::adopt_lock);
    cv_.wait(lock);
    lock.release();
  }
  void SignalAll() { cv_.notify_all(); }

 private:
  std::condition_variable cv_;
};

}  // namespace cellar
