// CommitThread: the thread that runs the tracer's write transactions, one at a time, while the
// scheduler's thread traces the next visit. Started once per run: a thread per commit cost a
// clone, its stack and its start-up at every visit.
//
// Thread safety: Start, Wait and busy() are called from one thread (the scheduler's),
// alternately: Start, then Wait before the next Start. The job runs on the commit thread.
// Internal to tracer/.
#pragma once

#include <functional>
#include <thread>

#include "engine/mutex.h"
#include "engine/status.h"
#include "engine/thread_annotations.h"

namespace cellar {

class CommitThread {
 public:
  CommitThread();
  CommitThread(const CommitThread&) = delete;
  CommitThread& operator=(const CommitThread&) = delete;
  // Finishes the job in flight, if any, then stops the thread.
  ~CommitThread();

  // A job was started and not yet waited for.
  bool busy() const { return busy_; }
  // Runs `job` on the commit thread. REQUIRES: !busy().
  void Start(std::function<Status()> job);
  // Waits for the job started last and returns its outcome. REQUIRES: busy(), and the calling
  // thread holds no transaction (the job may have to grow the map, which waits for every
  // transaction of the process: CheckNoTransactionHeld).
  Status Wait();

 private:
  void Loop();

  Mutex mu_;
  CondVar cv_;  // signalled when a job is started, one is done, or the thread is to stop
  std::function<Status()> job_ CELLAR_GUARDED_BY(mu_);  // started and not yet taken by Loop
  Status result_ CELLAR_GUARDED_BY(mu_);                // of the last job done
  bool done_ CELLAR_GUARDED_BY(mu_) = false;            // the last job started is done
  bool stop_ CELLAR_GUARDED_BY(mu_) = false;
  bool busy_ = false;   // the caller's thread only
  std::thread thread_;  // last: starts after the members above exist
};

}  // namespace cellar
