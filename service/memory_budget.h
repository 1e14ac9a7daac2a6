// Terrell service: one byte budget for the memory that clients make the service hold: request
// bodies and their parsed copies, decoded scenes, uploaded GPU scenes. Admission reserves
// against it *before* the bytes are allocated (a body's size from Content-Length, a texture's
// from its header), so many concurrent requests are refused with 503 + Retry-After instead of
// meeting the OOM killer; what could never fit is refused for good (413). Thread-safe.
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <string>

#include "renderer/core/result.h"

namespace terrell::service {

class MemoryBudget {
 public:
  explicit MemoryBudget(std::size_t limit_bytes);

  // Bytes held against the budget; given back when destroyed (or release()). Move-only. A
  // default-constructed one holds nothing and belongs to no budget.
  class Reservation {
   public:
    Reservation() = default;
    Reservation(Reservation&& o) noexcept;
    Reservation& operator=(Reservation&& o) noexcept;
    Reservation(const Reservation&) = delete;
    Reservation& operator=(const Reservation&) = delete;
    ~Reservation() { release(); }
    // Holds `more` bytes more, or fails as reserve() does (keeping what it held).
    Status grow(std::size_t more, const std::string& what);
    void release();
    // Gives back what it holds over `bytes` (nothing when it holds less).
    void shrink_to(std::size_t bytes);
    std::size_t bytes() const { return bytes_; }
    bool budget_bound() const { return budget_ != nullptr; }

   private:
    friend class MemoryBudget;
    Reservation(MemoryBudget* budget, std::size_t bytes) : budget_(budget), bytes_(bytes) {}
    MemoryBudget* budget_ = nullptr;
    std::size_t bytes_ = 0;
  };

  // Reserves `bytes` for `what` ("the request body", "decoded textures"). Fails with too_large
  // (413) when `bytes` alone is over the whole budget, overloaded (503) when it does not fit
  // now beside what others hold.
  Result<Reservation> reserve(std::size_t bytes, const std::string& what);
  // Binds an empty reservation to this budget so that grow() can be called on it.
  Reservation empty() { return Reservation(this, 0); }

  std::size_t limit() const { return limit_; }
  std::size_t used() const { return used_.load(); }
  std::size_t peak() const { return peak_.load(); }
  std::uint64_t refusals() const { return refusals_.load(); }

 private:
  bool take(std::size_t bytes);
  void give(std::size_t bytes);
  Error refusal(std::size_t bytes, const std::string& what);

  const std::size_t limit_;
  std::atomic<std::size_t> used_{0};
  std::atomic<std::size_t> peak_{0};
  std::atomic<std::uint64_t> refusals_{0};
};

// The default budget: half of the memory this process may use, which is the smaller of the
// machine's physical memory and the cgroup's limit (a container's memory.max / Kubernetes
// limits.memory). The other half is left to what is not reserved per request: the process
// and its libraries, the render workers' GL contexts and llvmpipe's bins, the allocator's
// slack. `cgroup_root` is for tests.
std::size_t default_memory_budget(const std::string& cgroup_root = "/sys/fs/cgroup");

}  // namespace terrell::service
