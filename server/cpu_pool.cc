// SPDX-License-Identifier: Apache-2.0
// File: server/cpu_pool.cc

#include "server/cpu_pool.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <utility>

namespace kin::server {

CpuPool::CpuPool(int num_threads, size_t max_queue)
    : CpuPool(CpuPoolOptions{std::max(1, num_threads), max_queue}) {}

CpuPool::CpuPool(const CpuPoolOptions& options)
    : options_([&] {
        CpuPoolOptions o = options;
        o.threads = std::max(1, o.threads);
        if (o.max_long <= 0) o.max_long = 8 * o.threads;
        return o;
      }()) {
  std::lock_guard<std::mutex> lock(mu_);
  for (int i = 0; i < options_.threads; ++i) StartWorkerLocked();
  if (options_.long_after.count() > 0) monitor_ = std::thread([this] { Monitor(); });
}

CpuPool::~CpuPool() { Shutdown(); }

void CpuPool::StartWorkerLocked() {
  workers_.emplace_back();
  ++normal_workers_;
  Worker* w = &workers_.back();
  w->thread = std::thread([this, w] { Loop(w); });
}

CpuPool::Enqueued CpuPool::Enqueue(std::function<void()>& task, bool bounded) {
  std::lock_guard<std::mutex> lock(mu_);
  if (stopping_) return Enqueued::kStopped;
  if (bounded && options_.max_queue != 0 && queue_.size() >= options_.max_queue) {
    return Enqueued::kFull;
  }
  queue_.push_back(std::move(task));
  work_cv_.notify_one();
  return Enqueued::kYes;
}

void CpuPool::Submit(std::function<void()> task) {
  if (Enqueue(task, /*bounded=*/false) == Enqueued::kStopped) task();  // after Shutdown: inline
}

bool CpuPool::TrySubmit(std::function<void()> task) {
  switch (Enqueue(task, /*bounded=*/true)) {
    case Enqueued::kYes: return true;
    case Enqueued::kFull: return false;
    case Enqueued::kStopped: break;
  }
  task();
  return true;
}

absl::Status CpuPool::ParallelFor(
    int64_t n, int64_t chunk, const std::function<absl::Status(int64_t begin, int64_t end)>& body) {
  // A helper that starts after the work is done returns at once; this thread waits only for
  // helpers busy with a claimed chunk, so a full queue cannot deadlock it.
  struct Job {
    std::atomic<int64_t> next{0};
    std::mutex mu;
    std::condition_variable cv;
    bool done = false;
    int active = 0;
    int64_t error_at = INT64_MAX;
    absl::Status error;
  };
  auto job = std::make_shared<Job>();
  auto run = [&, job](bool helper) {
    if (helper) {
      std::lock_guard<std::mutex> lock(job->mu);
      if (job->done) return;
      ++job->active;
    }
    for (;;) {
      const int64_t k0 = job->next.fetch_add(chunk);
      if (k0 >= n) break;
      absl::Status s = body(k0, std::min(n, k0 + chunk));
      if (!s.ok()) {
        std::lock_guard<std::mutex> lock(job->mu);
        if (k0 < job->error_at) {
          job->error_at = k0;
          job->error = std::move(s);  // moved, never shared between threads
        }
        job->next.store(n);  // stop everyone
        break;
      }
    }
    if (helper) {
      std::lock_guard<std::mutex> lock(job->mu);
      if (--job->active == 0) job->cv.notify_all();
    }
  };
  const int helpers = static_cast<int>(std::min<int64_t>(num_threads() - 1, n / chunk - 1));
  for (int h = 0; h < helpers; ++h) {
    // `run` refers to this frame's locals: safe because this thread waits below for every
    // helper that got past the `done` check.
    // Optional help: when the queue is full the owner does the work alone.
    (void)TrySubmit([run]() mutable { run(true); });
  }
  run(false);
  std::unique_lock<std::mutex> lock(job->mu);
  job->done = true;
  job->cv.wait(lock, [&] { return job->active == 0; });
  return std::move(job->error);
}

void CpuPool::Loop(Worker* w) {
  std::unique_lock<std::mutex> lock(mu_);
  w->tid = static_cast<pid_t>(syscall(SYS_gettid));
  for (;;) {
    ++idle_;
    work_cv_.wait(lock, [this] {
      return (stopping_ && queue_.empty()) || (!queue_.empty() && running_ < options_.threads);
    });
    --idle_;
    if (queue_.empty()) break;  // stopping, and everything queued has run
    std::function<void()> task = std::move(queue_.front());
    queue_.pop_front();
    ++running_;
    ++tasks_;
    w->busy = true;
    w->since = std::chrono::steady_clock::now();
    if (monitor_waiting_) monitor_cv_.notify_one();
    lock.unlock();
    task();
    task = nullptr;  // its captures are released outside the lock
    lock.lock();
    w->busy = false;
    if (w->demoted) {  // runs at a lower priority for good: make room for a fresh worker
      --long_running_;
      break;
    }
    --running_;
  }
  w->done = true;
  exit_cv_.notify_all();
}

void CpuPool::JoinFinishedLocked(std::unique_lock<std::mutex>& /*lock*/) {
  // A worker marks itself done under the lock and touches nothing of the pool afterwards, so
  // joining it here cannot wait on the lock we hold.
  for (auto it = workers_.begin(); it != workers_.end();) {
    if (it->done) {
      it->thread.join();
      it = workers_.erase(it);
    } else {
      ++it;
    }
  }
}

void CpuPool::Monitor() {
  const auto period =
      std::max<std::chrono::microseconds>(std::chrono::microseconds(500), options_.long_after / 2);
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_) {
    JoinFinishedLocked(lock);
    bool watching = false;
    const auto now = std::chrono::steady_clock::now();
    for (Worker& w : workers_) {
      if (!w.busy || w.demoted) continue;
      watching = true;
      if (now - w.since < options_.long_after || long_running_ >= options_.max_long) continue;
      w.demoted = true;
      --normal_workers_;
      --running_;
      ++long_running_;
      ++demoted_total_;
      // Best effort: a sandbox may forbid it, and the slot is freed all the same.
      if (options_.long_nice != 0) {
        (void)setpriority(PRIO_PROCESS, static_cast<id_t>(w.tid), options_.long_nice);
      }
      // Keep `threads` workers at normal priority (running or idle).
      while (normal_workers_ < options_.threads) StartWorkerLocked();
      work_cv_.notify_one();
    }
    if (watching) {
      monitor_cv_.wait_for(lock, period);
    } else {
      monitor_waiting_ = true;
      monitor_cv_.wait(lock);
      monitor_waiting_ = false;
    }
  }
}

void CpuPool::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) return;
    stopping_ = true;
  }
  work_cv_.notify_all();
  monitor_cv_.notify_all();
  if (monitor_.joinable()) monitor_.join();
  std::unique_lock<std::mutex> lock(mu_);
  exit_cv_.wait(lock, [this] {
    return std::all_of(workers_.begin(), workers_.end(), [](const Worker& w) { return w.done; });
  });
  JoinFinishedLocked(lock);
}

CpuPoolStats CpuPool::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  CpuPoolStats s;
  s.tasks = tasks_;
  s.demoted = demoted_total_;
  s.workers = static_cast<int>(
      std::count_if(workers_.begin(), workers_.end(), [](const Worker& w) { return !w.done; }));
  s.running = running_;
  s.long_running = long_running_;
  s.queued = queue_.size();
  return s;
}

}  // namespace kin::server
