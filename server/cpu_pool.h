// SPDX-License-Identifier: Apache-2.0
// File: server/cpu_pool.h
//
// A pool of worker threads for the service's CPU work (IK, batch FK, skeleton compilation), so
// that gRPC's own threads stay free to move bytes. FIFO queue, optionally bounded.
//
// Fairness: at most `threads` tasks run at normal priority at once. A task still running after
// `long_after` is demoted: it stops counting against `threads` (and its worker thread's nice
// value becomes `long_nice` when that is not 0), so the next queued task starts at once on
// another worker (a new thread when none is idle). Short work therefore never waits behind long
// work — a few long IK solves on a 2-thread pool no longer block every FK batch or small IK.
// While both run, the kernel shares the CPUs between them; with `long_nice` = 10 it gives the
// short work most of it (nice 10 weighs about a tenth of nice 0), at the price of letting other
// processes starve the long work, hence 0 by default.
// At most `max_long` tasks are demoted at once (beyond that a long task keeps its slot), so the
// pool never runs more than `threads` + `max_long` workers. A demoted worker exits when its
// task ends (raising a thread's priority back needs CAP_SYS_NICE, which containers rarely
// have); fresh workers are started by the pool's monitor thread, at normal priority.
//
// Shutdown() runs what is queued, then waits for every worker.

#ifndef KINEMATICS_SERVER_CPU_POOL_H_
#define KINEMATICS_SERVER_CPU_POOL_H_

#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <list>
#include <mutex>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"

namespace kin::server {

struct CpuPoolOptions {
  int threads = 1;       // tasks running at normal priority at once
  size_t max_queue = 0;  // tasks waiting at most (TrySubmit refuses beyond); 0: unbounded
  // A task running longer than this is demoted (see above); zero or negative: never.
  std::chrono::microseconds long_after{2000};
  int long_nice = 0;  // nice value of a demoted worker (see --long_task_nice)
  int max_long = 0;   // demoted tasks at once; 0: 8 x threads
};

// CpuPoolStats: counters for tests, logs and metrics.
struct CpuPoolStats {
  int64_t tasks = 0;     // tasks started
  int64_t demoted = 0;   // tasks demoted as long
  int workers = 0;       // worker threads alive now
  int running = 0;       // tasks running at normal priority now
  int long_running = 0;  // demoted tasks running now
  size_t queued = 0;
};

class CpuPool {
 public:
  explicit CpuPool(const CpuPoolOptions& options);
  // `max_queue`: as CpuPoolOptions; long tasks are demoted after the default 2 ms.
  explicit CpuPool(int num_threads, size_t max_queue = 0);
  ~CpuPool();
  CpuPool(const CpuPool&) = delete;
  CpuPool& operator=(const CpuPool&) = delete;

  // Submit
  //
  // Runs `task` on a worker. After Shutdown() the task runs inline on the caller.
  void Submit(std::function<void()> task);

  // TrySubmit
  //
  // As Submit, but returns false (and drops `task`) when `max_queue` tasks are already
  // waiting: the caller answers "overloaded" instead of queueing without bound.
  [[nodiscard]] bool TrySubmit(std::function<void()> task);

  // ParallelFor
  //
  // Runs body(begin, end) over [0, n) in chunks of `chunk` items, which this thread and idle
  // workers claim in turn: the caller works too, and offers the work to at most
  // min(num_threads() - 1, n / chunk - 1) helpers. Help is optional: a helper is queued with
  // TrySubmit, so a full queue leaves the caller doing the work alone, and a helper that
  // starts after the work is done returns at once; the caller waits only for helpers busy
  // with a claimed chunk, so a full queue cannot deadlock it. The first error stops every
  // participant and, by chunk order (the lowest `begin` among the failed chunks), is returned.
  // `body` may run on several threads at once.
  [[nodiscard]] absl::Status ParallelFor(
      int64_t n, int64_t chunk,
      const std::function<absl::Status(int64_t begin, int64_t end)>& body);

  // Shutdown
  //
  // Finishes the queued tasks and waits for the workers. Idempotent.
  void Shutdown();

  int num_threads() const { return options_.threads; }
  CpuPoolStats stats() const;

 private:
  struct Worker {  // fields other than `thread` and `tid` are guarded by mu_
    std::thread thread;
    pid_t tid = 0;
    bool busy = false;
    bool demoted = false;
    bool done = false;  // Loop has returned; `thread` may be joined
    std::chrono::steady_clock::time_point since;
  };
  void StartWorkerLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void Loop(Worker* w);
  void Monitor();
  void JoinFinishedLocked(std::unique_lock<std::mutex>& lock) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  enum class Enqueued { kYes, kFull, kStopped };
  Enqueued Enqueue(std::function<void()>& task, bool bounded);

  const CpuPoolOptions options_;
  // Guards the queue, the workers (their state fields included) and every count below; the
  // condition variables wait on it. Never held while a task runs.
  mutable std::mutex mu_;
  std::condition_variable work_cv_;     // a task can start, or stopping
  std::condition_variable monitor_cv_;  // a task started, or stopping
  std::condition_variable exit_cv_;     // a worker returned
  std::deque<std::function<void()>> queue_ ABSL_GUARDED_BY(mu_);
  std::list<Worker> workers_ ABSL_GUARDED_BY(mu_);  // stable addresses
  int idle_ ABSL_GUARDED_BY(mu_) = 0;               // workers waiting for work
  int normal_workers_ ABSL_GUARDED_BY(mu_) = 0;     // workers alive and not demoted
  int running_ ABSL_GUARDED_BY(mu_) = 0;            // tasks running at normal priority
  int long_running_ ABSL_GUARDED_BY(mu_) = 0;       // demoted tasks running
  int64_t tasks_ ABSL_GUARDED_BY(mu_) = 0;
  int64_t demoted_total_ ABSL_GUARDED_BY(mu_) = 0;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  // The monitor sleeps until a task starts.
  bool monitor_waiting_ ABSL_GUARDED_BY(mu_) = false;
  std::thread monitor_;  // started by the constructor, joined by Shutdown
};

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_CPU_POOL_H_
