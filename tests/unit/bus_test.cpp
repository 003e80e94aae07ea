// The bus: memq:// in one process delivers every message, in order, to every subscriber;
// URLs that could send traffic off this machine are refused.
#include "common/bus.hpp"

#include <gtest/gtest.h>

namespace gleb {
namespace {

TEST(Bus, MemqDeliversInOrderToEachSubscriber) {
  Bus bus("memq://");
  auto a = bus.Subscribe({"A"});
  auto b = bus.Subscribe({"A", "B"});
  for (uint8_t i = 0; i < 200; ++i) bus.Publish(i % 2 ? "A" : "B", &i, 1);
  int na = 0, nb = 0;
  for (int i = 0; i < 100; ++i) {
    auto m = a->Pop(std::chrono::milliseconds(2000));
    ASSERT_TRUE(m);
    EXPECT_EQ(m->data[0], 2 * i + 1);
    ++na;
  }
  for (int i = 0; i < 200; ++i) {
    auto m = b->Pop(std::chrono::milliseconds(2000));
    ASSERT_TRUE(m);
    EXPECT_EQ(m->data[0], i);
    ++nb;
  }
  EXPECT_EQ(na, 100);
  EXPECT_EQ(nb, 200);
  EXPECT_FALSE(a->Pop(std::chrono::milliseconds(50)));  // a timeout, not a hang
}

TEST(Bus, RefusesUrlsThatLeaveTheMachine) {
  EXPECT_THROW(Bus("udpm://239.255.76.67:7667"), std::runtime_error);
  EXPECT_THROW(Bus("tcpq://1.2.3.4:7700"), std::runtime_error);
}

TEST(Bus, ChannelNamesAreNamespacedByRun) {
  EXPECT_EQ(Channel("run1", "STEP"), "GLEB_run1_STEP");
  EXPECT_NE(Channel("run1", "STEP"), Channel("run2", "STEP"));
}

}  // namespace
}  // namespace gleb
