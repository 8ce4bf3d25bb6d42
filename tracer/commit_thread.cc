#include "tracer/commit_thread.h"

#include <utility>

#include "engine/env.h"

namespace cellar {

CommitThread::CommitThread() : thread_([this] { Loop(); }) {}

CommitThread::~CommitThread() {
  {
    MutexLock lock(&mu_);
    stop_ = true;
  }
  cv_.SignalAll();
  thread_.join();
}

void CommitThread::Start(std::function<Status()> job) {
  {
    MutexLock lock(&mu_);
    job_ = std::move(job);
    done_ = false;
  }
  busy_ = true;
  cv_.SignalAll();
}

Status CommitThread::Wait() {
  CheckNoTransactionHeld("the commit of the visit in flight");
  MutexLock lock(&mu_);
  while (!done_) cv_.Wait(&mu_);
  busy_ = false;
  return std::move(result_);
}

void CommitThread::Loop() {
  mu_.Lock();
  for (;;) {
    while (job_ == nullptr && !stop_) cv_.Wait(&mu_);
    if (job_ == nullptr) break;  // stopped, nothing left to do
    std::function<Status()> job = std::move(job_);
    job_ = nullptr;
    mu_.Unlock();
    Status s = job();
    mu_.Lock();
    result_ = std::move(s);
    done_ = true;
    cv_.SignalAll();
  }
  mu_.Unlock();
}

}  // namespace cellar
