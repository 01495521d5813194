// SPDX-License-Identifier: Apache-2.0
// File: server/skeleton_cache.h
//
// The server's cache of compiled skeletons ("solver sessions cached per skeleton"). Each entry
// holds the immutable Model, shared by every thread, and a pool of Scratch objects (a Workspace
// and the other buffers one request writes), so that a request on a cached skeleton neither
// compiles nor allocates solver memory. Keys are content hashes:
//
//   skeleton id = SHA-256 (hex) of CanonicalSkeletonBytes(model.skeleton), the normalized
//                 skeleton serialized field by field in a fixed order (no protobuf, no map
//                 iteration), so every replica and every restart computes the same id;
//   source key  = SHA-256 of the deterministic serialization of the SkeletonSource as sent
//                 (URDF or BVH text with bvh_scale, or a skeleton message), an alias that lets a
//                 repeated registration or an inline skeleton find its entry without parsing or
//                 compiling anything.
//
// Bounded by entry count and by approximate memory (Model::MemoryBytes plus the scratch pool);
// least recently used entries are evicted first. Thread-safe: one mutex around the index; the
// entries themselves are shared_ptrs, so an evicted entry lives on until its last request ends.

#ifndef KINEMATICS_SERVER_SKELETON_CACHE_H_
#define KINEMATICS_SERVER_SKELETON_CACHE_H_

#include <condition_variable>
#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <vector>
#include "absl/base/thread_annotations.h"
#include "absl/functional/function_ref.h"
#include "absl/strings/string_view.h"

#include <Eigen/Core>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "kinematics/model.h"
#include "kinematics/pose.h"
#include "kinematics/workspace.h"
#include "server/ik_convert.h"

namespace kin::server {

// CanonicalSkeletonBytes
//
// A byte string that determines the skeleton exactly: a version tag, then every field of every
// frame in order, strings length-prefixed, integers and IEEE doubles little-endian (-0.0
// written as +0.0, quaternions with w >= 0).
std::string CanonicalSkeletonBytes(const Skeleton& skeleton);

// Sha256Hex
//
// SHA-256 of `bytes` as 64 lowercase hex digits (OpenSSL libcrypto).
std::string Sha256Hex(absl::string_view bytes);

// Scratch
//
// Everything one request on one Model writes, leased from the entry's pool: the core library's
// Workspace (FK, Jacobian) with the 6 x nv Jacobian matrix it fills, and IkScratch (IK and
// Cartesian paths; it holds no Workspace of its own). Handlers use `ws` / `jacobian` for FK and
// Jacobian requests, `ik` for IK ones. Sized from the Model at construction.
struct Scratch {
  explicit Scratch(const Model& model);
  Workspace ws;
  Eigen::MatrixXd jacobian;  // 6 x nv
  IkScratch ik;              // IK solver state (see ik_convert.h)
};

// SkeletonEntry
//
// One cached skeleton: id, compiled model, and its pool of scratch objects.
class SkeletonEntry {
 public:
  SkeletonEntry(std::string id, std::shared_ptr<const Model> model, size_t max_idle_scratch);

  const std::string& id() const { return id_; }
  const Model& model() const { return *model_; }
  const std::shared_ptr<const Model>& model_ptr() const { return model_; }
  // Approximate memory of the entry, with a full scratch pool.
  size_t bytes() const { return bytes_; }

  // Lease
  //
  // A Scratch borrowed from the pool, returned to it on destruction.
  class Lease {
   public:
    Lease(SkeletonEntry* entry, std::unique_ptr<Scratch> scratch)
        : entry_(entry), scratch_(std::move(scratch)) {}
    Lease(Lease&&) = default;
    Lease& operator=(Lease&&) = default;
    ~Lease();
    Scratch& operator*() { return *scratch_; }
    Scratch* operator->() { return scratch_.get(); }

   private:
    SkeletonEntry* entry_;
    std::unique_ptr<Scratch> scratch_;
  };

  // Acquire
  //
  // An idle Scratch from the pool, or a new one when all are in use (the only allocation, and
  // only while the number of concurrent requests on this skeleton grows).
  Lease Acquire();

  // Number of Scratch objects ever created (tests and stats).
  size_t scratch_created() const;

 private:
  friend class Lease;
  void Release(std::unique_ptr<Scratch> scratch);

  const std::string id_;
  const std::shared_ptr<const Model> model_;
  const size_t max_idle_;
  size_t bytes_ = 0;
  mutable std::mutex mu_;  // guards the idle list and the count
  std::vector<std::unique_ptr<Scratch>> idle_ ABSL_GUARDED_BY(mu_);
  size_t created_ ABSL_GUARDED_BY(mu_) = 0;
};

using EntryPtr = std::shared_ptr<SkeletonEntry>;

// CacheOptions
struct CacheOptions {
  size_t max_entries = 1024;
  size_t max_bytes = size_t{256} << 20;
  // Idle Scratch objects kept per entry (more may exist while busy).
  size_t max_idle_scratch = 8;
};

// CacheStats
struct CacheStats {
  size_t entries = 0;
  size_t bytes = 0;
  uint64_t hits = 0;      // lookups by id or by source that found an entry
  uint64_t misses = 0;    // lookups that found nothing
  uint64_t compiles = 0;  // entries inserted (each is one compilation)
  uint64_t evictions = 0;
  uint64_t builds = 0;         // models built by FindOrBuildBySource (one per distinct source)
  uint64_t shared_builds = 0;  // FindOrBuildBySource calls that waited for another's build
};

// SkeletonCache
class SkeletonCache {
 public:
  explicit SkeletonCache(const CacheOptions& options) : options_(options) {}

  // Find
  //
  // The entry registered under `skeleton_id`, made most recently used. kNotFound, saying to
  // register again, when unknown or evicted.
  [[nodiscard]] absl::StatusOr<EntryPtr> Find(absl::string_view skeleton_id);

  // FindOrBuildBySource
  //
  // The entry whose raw input hashed to `source_key`; when there is none, `build` makes the
  // model (outside the lock) and it is inserted as by Insert. Concurrent calls with the same key
  // share one build: the first builds, the others wait for it and get its entry (or its error;
  // errors are not cached, so a later call builds again). *already_cached is false only for
  // the caller whose build inserted a new entry. A waiter waits until `wait_deadline` at most
  // (then kDeadlineExceeded); when the build it waited for stopped at its own caller's
  // deadline or cancellation, the waiter tries again (and may build itself).
  [[nodiscard]] absl::StatusOr<EntryPtr> FindOrBuildBySource(
      const std::string& source_key,
      absl::FunctionRef<absl::StatusOr<std::shared_ptr<const Model>>()> build, bool* already_cached,
      absl::Time wait_deadline = absl::InfiniteFuture());

  // Insert
  //
  // Caches `model` (already compiled) under the id of its normalized skeleton and the alias
  // `source_key` (may be empty). When the id is already cached the existing entry is kept and
  // returned and *already_cached set. kResourceExhausted when the entry alone exceeds the
  // memory bound. May evict least recently used entries.
  [[nodiscard]] absl::StatusOr<EntryPtr> Insert(std::shared_ptr<const Model> model,
                                                const std::string& source_key,
                                                bool* already_cached);

  CacheStats stats() const;
  const CacheOptions& options() const { return options_; }

 private:
  struct Node {
    EntryPtr entry;
    std::vector<std::string> source_keys;
  };
  using List = std::list<Node>;
  // One build in progress, awaited by the other callers with its key.
  struct Build {
    std::mutex mu;  // guards done and result; done_cv signals done
    std::condition_variable done_cv;
    bool done ABSL_GUARDED_BY(mu) = false;
    absl::StatusOr<EntryPtr> result ABSL_GUARDED_BY(mu);
  };
  void EvictLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  const CacheOptions options_;
  // Guards the index (list and maps), the builds in progress, the byte count and the stats;
  // never held while a model is built or a Build is awaited.
  mutable std::mutex mu_;
  List lru_ ABSL_GUARDED_BY(mu_);  // front = most recently used
  absl::flat_hash_map<std::string, List::iterator> by_id_ ABSL_GUARDED_BY(mu_);
  absl::flat_hash_map<std::string, List::iterator> by_source_ ABSL_GUARDED_BY(mu_);
  // By source key.
  absl::flat_hash_map<std::string, std::shared_ptr<Build>> builds_ ABSL_GUARDED_BY(mu_);
  size_t bytes_ ABSL_GUARDED_BY(mu_) = 0;
  CacheStats stats_ ABSL_GUARDED_BY(mu_);
};

}  // namespace kin::server

#endif  // KINEMATICS_SERVER_SKELETON_CACHE_H_
