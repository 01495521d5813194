// SPDX-License-Identifier: Apache-2.0
// File: server/skeleton_cache.cc

#include "server/skeleton_cache.h"

#include "kinematics/text.h"

#include <cstdint>
#include <cstring>

#include <openssl/evp.h>

#include "absl/strings/str_cat.h"

namespace kin::server {
namespace {

// Appenders of the canonical encoding.
void PutU64(std::string* out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void PutDouble(std::string* out, double d) {
  if (d == 0.0) d = 0.0;  // -0.0 -> +0.0
  uint64_t bits;
  std::memcpy(&bits, &d, sizeof bits);
  PutU64(out, bits);
}
void PutString(std::string* out, const std::string& s) {
  PutU64(out, s.size());
  out->append(s);
}
void PutDoubles(std::string* out, const std::vector<double>& v) {
  PutU64(out, v.size());
  for (double d : v) PutDouble(out, d);
}

size_t ScratchBytes(const Model& model) {
  return sizeof(Scratch) + model.num_frames() * sizeof(Pose) +
         size_t{2} * 6 * static_cast<size_t>(model.nv) * sizeof(double) +
         static_cast<size_t>(model.nq + model.nv) * sizeof(double) * 8;
}

}  // namespace

std::string CanonicalSkeletonBytes(const Skeleton& skeleton) {
  std::string out = "kinematics.skeleton.v1";
  out.push_back('\0');
  PutString(&out, skeleton.name);
  PutU64(&out, skeleton.frames.size());
  for (const FrameSpec& f : skeleton.frames) {
    PutString(&out, f.name);
    PutString(&out, f.parent);
    PutString(&out, f.joint_name);
    PutU64(&out, static_cast<uint64_t>(f.type));
    for (int i = 0; i < 3; ++i) PutDouble(&out, f.position[i]);
    Eigen::Quaterniond q = f.orientation;
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    PutDouble(&out, q.w());
    PutDouble(&out, q.x());
    PutDouble(&out, q.y());
    PutDouble(&out, q.z());
    for (int i = 0; i < 3; ++i) PutDouble(&out, f.axis[i]);
    PutDoubles(&out, f.lower);
    PutDoubles(&out, f.upper);
    out.push_back(f.mimic.has_value() ? '\1' : '\0');
    if (f.mimic.has_value()) {
      PutString(&out, f.mimic->leader);
      PutDouble(&out, f.mimic->multiplier);
      PutDouble(&out, f.mimic->offset);
    }
  }
  return out;
}

std::string Sha256Hex(absl::string_view bytes) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * static_cast<size_t>(length));  // length <= EVP_MAX_MD_SIZE
  for (unsigned int i = 0; i < length; ++i) {
    hex.push_back(kHex[digest[i] >> 4]);
    hex.push_back(kHex[digest[i] & 0xf]);
  }
  return hex;
}

Scratch::Scratch(const Model& model)
    : ws(model), jacobian(Eigen::MatrixXd::Zero(6, model.nv)), ik(model) {}

SkeletonEntry::SkeletonEntry(std::string id, std::shared_ptr<const Model> model,
                             size_t max_idle_scratch)
    : id_(std::move(id)), model_(std::move(model)), max_idle_(max_idle_scratch) {
  bytes_ = sizeof(*this) + model_->MemoryBytes() + max_idle_ * ScratchBytes(*model_);
}

SkeletonEntry::Lease::~Lease() {
  if (scratch_ != nullptr) entry_->Release(std::move(scratch_));
}

SkeletonEntry::Lease SkeletonEntry::Acquire() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!idle_.empty()) {
      std::unique_ptr<Scratch> s = std::move(idle_.back());
      idle_.pop_back();
      return Lease(this, std::move(s));
    }
    ++created_;
  }
  return Lease(this, std::make_unique<Scratch>(*model_));
}

void SkeletonEntry::Release(std::unique_ptr<Scratch> scratch) {
  std::lock_guard<std::mutex> lock(mu_);
  if (idle_.size() < max_idle_) idle_.push_back(std::move(scratch));
}

size_t SkeletonEntry::scratch_created() const {
  std::lock_guard<std::mutex> lock(mu_);
  return created_;
}

absl::StatusOr<EntryPtr> SkeletonCache::Find(absl::string_view skeleton_id) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = by_id_.find(skeleton_id);
  if (it == by_id_.end()) {
    ++stats_.misses;
    return absl::NotFoundError(absl::StrCat(
        "skeleton_id ", Echo(skeleton_id),
        " is not registered on this server (unknown, evicted or from before a restart): "
        "register the skeleton again"));
  }
  ++stats_.hits;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->entry;
}

absl::StatusOr<EntryPtr> SkeletonCache::FindOrBuildBySource(
    const std::string& source_key,
    absl::FunctionRef<absl::StatusOr<std::shared_ptr<const Model>>()> build, bool* already_cached,
    absl::Time wait_deadline) {
  for (;;) {
    std::shared_ptr<Build> pending;
    bool builder = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      auto it = by_source_.find(source_key);
      if (it != by_source_.end()) {
        ++stats_.hits;
        lru_.splice(lru_.begin(), lru_, it->second);
        *already_cached = true;
        return it->second->entry;
      }
      auto [b, inserted] = builds_.try_emplace(source_key, nullptr);
      if (inserted) {
        b->second = std::make_shared<Build>();
        builder = true;
        ++stats_.misses;
        ++stats_.builds;
      } else {
        ++stats_.shared_builds;
      }
      pending = b->second;
    }
    if (!builder) {
      absl::StatusOr<EntryPtr> result;
      {
        std::unique_lock<std::mutex> lock(pending->mu);
        const auto done = [&] { return pending->done; };
        if (wait_deadline == absl::InfiniteFuture()) {
          pending->done_cv.wait(lock, done);
        } else if (!pending->done_cv.wait_until(lock, absl::ToChronoTime(wait_deadline), done)) {
          return absl::DeadlineExceededError(
              "the call's deadline passed while another call registered the same skeleton");
        }
        result = pending->result;
      }
      const absl::StatusCode code = result.status().code();
      if (code == absl::StatusCode::kDeadlineExceeded || code == absl::StatusCode::kCancelled) {
        continue;  // the builder's own deadline, not this caller's: try again
      }
      *already_cached = true;
      return result;
    }
    absl::StatusOr<EntryPtr> result;
    absl::StatusOr<std::shared_ptr<const Model>> model = build();
    if (model.ok()) {
      result = Insert(*std::move(model), source_key, already_cached);
    } else {
      result = model.status();
    }
    {
      // Inserted (or failed) first, then no longer pending: a caller arriving in between finds
      // the entry by its source.
      std::lock_guard<std::mutex> lock(mu_);
      builds_.erase(source_key);
    }
    {
      std::lock_guard<std::mutex> lock(pending->mu);
      pending->result = result;
      pending->done = true;
    }
    pending->done_cv.notify_all();
    return result;
  }
}

absl::StatusOr<EntryPtr> SkeletonCache::Insert(std::shared_ptr<const Model> model,
                                               const std::string& source_key,
                                               bool* already_cached) {
  // Hash outside the lock.
  std::string id = Sha256Hex(CanonicalSkeletonBytes(model->skeleton));
  auto entry = std::make_shared<SkeletonEntry>(id, std::move(model), options_.max_idle_scratch);
  if (entry->bytes() > options_.max_bytes) {
    return absl::ResourceExhaustedError(
        absl::StrCat("skeleton '", entry->model().skeleton.name, "' needs about ", entry->bytes(),
                     " bytes of cache, more than the server's whole cache (--max_cache_mb = ",
                     options_.max_bytes >> 20, ")"));
  }
  std::lock_guard<std::mutex> lock(mu_);
  auto it = by_id_.find(id);
  if (it != by_id_.end()) {
    *already_cached = true;
    lru_.splice(lru_.begin(), lru_, it->second);
    if (!source_key.empty() && !by_source_.contains(source_key)) {
      it->second->source_keys.push_back(source_key);
      by_source_.emplace(source_key, it->second);
    }
    return it->second->entry;
  }
  *already_cached = false;
  lru_.push_front(Node{entry, {}});
  by_id_.emplace(id, lru_.begin());
  if (!source_key.empty()) {
    lru_.front().source_keys.push_back(source_key);
    by_source_.emplace(source_key, lru_.begin());
  }
  bytes_ += entry->bytes();
  ++stats_.compiles;
  EvictLocked();
  return entry;
}

void SkeletonCache::EvictLocked() {
  // Never evict the entry just inserted (at the front).
  while (lru_.size() > 1 && (lru_.size() > options_.max_entries || bytes_ > options_.max_bytes)) {
    Node& victim = lru_.back();
    for (const std::string& key : victim.source_keys) by_source_.erase(key);
    by_id_.erase(victim.entry->id());
    bytes_ -= victim.entry->bytes();
    ++stats_.evictions;
    lru_.pop_back();
  }
}

CacheStats SkeletonCache::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  CacheStats s = stats_;
  s.entries = lru_.size();
  s.bytes = bytes_;
  return s;
}

}  // namespace kin::server
