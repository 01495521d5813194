// File: server/cpu_pool.h
//
// A fixed pool of worker threads for the service's CPU work (IK, batch FK, skeleton
// compilation), so that gRPC's own threads stay free to move bytes. FIFO, unbounded queue;
// Shutdown() runs what is queued, then joins.

#ifndef KINEMATICS_SERVER_CPU_POOL_H_
#define KINEMATICS_SERVER_CPU_POOL_H_

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace kin::server {

class CpuPool {
 public:
  // `max_queue`: tasks waiting at most (TrySubmit refuses beyond); 0 means unbounded.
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

  // Shutdown
  //
  // Finishes the queued tasks and joins the workers. Idempotent.
  void Shutdown();

  int num_threads() const { return static_cast<int>(threads_.size()); }

 private:
  void Loop();

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  size_t max_queue_ = 0;
  std::vector<std::thread> threads_;
};

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_CPU_POOL_H_
