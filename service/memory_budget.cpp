// Terrell service: the memory budget (see memory_budget.h).
#include "service/memory_budget.h"

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <utility>

namespace terrell::service {

MemoryBudget::MemoryBudget(std::size_t limit_bytes) : limit_(limit_bytes) {}

MemoryBudget::Reservation::Reservation(Reservation&& o) noexcept
    : budget_(std::exchange(o.budget_, nullptr)), bytes_(std::exchange(o.bytes_, 0)) {}

MemoryBudget::Reservation& MemoryBudget::Reservation::operator=(Reservation&& o) noexcept {
  if (this != &o) {
    release();
    budget_ = std::exchange(o.budget_, nullptr);
    bytes_ = std::exchange(o.bytes_, 0);
  }
  return *this;
}

Status MemoryBudget::Reservation::grow(std::size_t more, const std::string& what) {
  if (budget_ == nullptr)
    return make_error(ErrorCode::internal, "grow() on an unbound reservation");
  if (more == 0) return {};
  if (bytes_ + more > budget_->limit_ || !budget_->take(more)) {
    return budget_->refusal(bytes_ + more, what);
  }
  bytes_ += more;
  return {};
}

void MemoryBudget::Reservation::shrink_to(std::size_t bytes) {
  if (budget_ == nullptr || bytes >= bytes_) return;
  budget_->give(bytes_ - bytes);
  bytes_ = bytes;
}

void MemoryBudget::Reservation::release() {
  if (budget_ != nullptr && bytes_ > 0) budget_->give(bytes_);
  bytes_ = 0;
}

bool MemoryBudget::take(std::size_t bytes) {
  std::size_t used = used_.load();
  do {
    if (bytes > limit_ || used > limit_ - bytes) return false;
  } while (!used_.compare_exchange_weak(used, used + bytes));
  std::size_t peak = peak_.load();
  while (used + bytes > peak && !peak_.compare_exchange_weak(peak, used + bytes)) {
  }
  return true;
}

void MemoryBudget::give(std::size_t bytes) { used_.fetch_sub(bytes); }

Error MemoryBudget::refusal(std::size_t bytes, const std::string& what) {
  ++refusals_;
  if (bytes > limit_) {
    return make_error(ErrorCode::too_large,
                      what + " needs " + std::to_string(bytes) +
                          " bytes of memory, over the service's whole memory budget of " +
                          std::to_string(limit_) + " bytes");
  }
  return make_error(ErrorCode::overloaded,
                    what + " needs " + std::to_string(bytes) +
                        " bytes of memory and the service's memory budget (" +
                        std::to_string(limit_) + " bytes, " + std::to_string(used_.load()) +
                        " in use) cannot hold it now; try again later");
}

Result<MemoryBudget::Reservation> MemoryBudget::reserve(std::size_t bytes,
                                                        const std::string& what) {
  if (!take(bytes)) return refusal(bytes, what);
  return Reservation(this, bytes);
}

namespace {

// A cgroup limit in bytes, or 0 when there is none ("max") or it cannot be read.
std::size_t read_limit(const std::string& path) {
  std::ifstream f(path);
  std::string v;
  if (!(f >> v) || v.empty() || v == "max") return 0;
  try {
    const unsigned long long n = std::stoull(v);
    // cgroup v1 reports "no limit" as a huge page-rounded number.
    return n >= (1ULL << 60) ? 0 : static_cast<std::size_t>(n);
  } catch (...) {
    return 0;
  }
}

}  // namespace

std::size_t default_memory_budget(const std::string& cgroup_root) {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGESIZE);
  std::size_t total = pages > 0 && page > 0
                          ? static_cast<std::size_t>(pages) * static_cast<std::size_t>(page)
                          : std::size_t{4} << 30;
  for (const char* file : {"/memory.max", "/memory/memory.limit_in_bytes"}) {
    if (const std::size_t limit = read_limit(cgroup_root + file); limit > 0) {
      total = std::min(total, limit);
    }
  }
  return std::max<std::size_t>(total / 2, std::size_t{64} << 20);
}

}  // namespace terrell::service
