// Terrell service: the memory budget (reservations, refusals, the default from the machine
// and the cgroup) without a server.
#include "service/memory_budget.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

namespace terrell::service {
namespace {

TEST(MemoryBudget, ReservationsHoldAndGiveBack) {
  MemoryBudget b(1000);
  {
    auto r = b.reserve(600, "a body");
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(b.used(), 600u);
    auto no = b.reserve(500, "another body");  // fits the budget, not beside the first
    ASSERT_FALSE(no.has_value());
    EXPECT_EQ(no.error().code, ErrorCode::overloaded);
    EXPECT_NE(no.error().message.find("another body"), std::string::npos);
    MemoryBudget::Reservation moved = std::move(*r);
    EXPECT_EQ(moved.bytes(), 600u);
    EXPECT_EQ(b.used(), 600u);
    ASSERT_TRUE(moved.grow(400, "more").has_value());
    EXPECT_EQ(b.used(), 1000u);
    EXPECT_FALSE(moved.grow(1, "one more").has_value());
    EXPECT_EQ(moved.bytes(), 1000u);  // a failed grow keeps what it held
  }
  EXPECT_EQ(b.used(), 0u);
  EXPECT_EQ(b.peak(), 1000u);
  EXPECT_EQ(b.refusals(), 2u);
}

TEST(MemoryBudget, WhatCanNeverFitIsTooLarge) {
  MemoryBudget b(1000);
  auto r = b.reserve(1001, "the request body");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::too_large);
  auto e = b.empty();
  EXPECT_EQ(e.grow(2000, "decoding").error().code, ErrorCode::too_large);
  EXPECT_EQ(b.used(), 0u);
}

// Eight threads reserving and releasing at random never see more than the limit in use.
TEST(MemoryBudget, ConcurrentReservationsNeverPassTheLimit) {
  MemoryBudget b(10000);
  std::vector<std::thread> threads;
  std::atomic<bool> over{false};
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 20000; ++i) {
        auto r = b.reserve(static_cast<std::size_t>(100 + (i * 37 + t * 11) % 3000), "x");
        if (b.used() > b.limit()) over = true;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_FALSE(over.load());
  EXPECT_EQ(b.used(), 0u);
  EXPECT_LE(b.peak(), b.limit());
}

// Half of the smaller of physical memory and the cgroup's limit (v2 memory.max, v1
// memory.limit_in_bytes); "max" and v1's huge "no limit" value mean no limit.
TEST(MemoryBudget, DefaultIsHalfOfTheSmallerOfRamAndTheCgroupLimit) {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  const std::size_t ram = static_cast<std::size_t>(pages) * static_cast<std::size_t>(page);
  const std::string root = testing::output_dir() + "/cgroup-" + std::to_string(::getpid());
  std::filesystem::create_directories(root + "/memory");
  auto write = [](const std::string& path, const std::string& text) {
    std::ofstream(path) << text << "\n";
  };
  EXPECT_EQ(default_memory_budget(root + "/none"), ram / 2);
  write(root + "/memory.max", "max");
  EXPECT_EQ(default_memory_budget(root), ram / 2);
  write(root + "/memory.max", "2147483648");
  EXPECT_EQ(default_memory_budget(root), std::size_t{1} << 30);
  std::filesystem::remove(root + "/memory.max");
  write(root + "/memory/memory.limit_in_bytes", "9223372036854771712");  // v1: no limit
  EXPECT_EQ(default_memory_budget(root), ram / 2);
  write(root + "/memory/memory.limit_in_bytes", "1073741824");
  EXPECT_EQ(default_memory_budget(root), std::size_t{512} << 20);
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace terrell::service
