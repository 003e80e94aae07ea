// The bus: memq:// in one process delivers every message, in order, to every subscriber;
// URLs that could send traffic off this machine are refused; every wait ends at its timeout,
// with or without a spin.
#include "common/bus.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <thread>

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

// The in-process bus hands the published bytes to the inboxes in the publishing thread: after
// Publish returns they are there (no dispatch thread), byte for byte, in publish order, in
// every inbox subscribed to the channel.
TEST(Bus, InProcessDeliversTheExactBytesToEverySubscriberInPublishOrder) {
  Bus bus("memq://");
  EXPECT_TRUE(bus.in_process());
  auto a = bus.Subscribe({"X"});
  auto b = bus.Subscribe({"X", "Y"});
  auto c = bus.Subscribe({"Y"});
  std::mt19937 rng(7);
  std::vector<BusMessage> sent;
  for (int i = 0; i < 300; ++i) {
    BusMessage m{i % 3 ? "X" : "Y", std::vector<uint8_t>(rng() % 5000 + 1)};
    for (auto& byte : m.data) byte = static_cast<uint8_t>(rng());
    bus.Publish(m.channel, m.data.data(), m.data.size());
    sent.push_back(std::move(m));
  }
  EXPECT_EQ(a->size(), 200u);  // delivered already, before anyone waits
  EXPECT_EQ(b->size(), 300u);
  EXPECT_EQ(c->size(), 100u);
  auto expect = [&](Inbox* in, const std::vector<std::string>& channels) {
    for (const BusMessage& m : sent) {
      if (std::find(channels.begin(), channels.end(), m.channel) == channels.end()) continue;
      auto got = in->Pop(std::chrono::milliseconds(0));
      ASSERT_TRUE(got);
      EXPECT_EQ(got->channel, m.channel);
      ASSERT_EQ(got->data, m.data);
    }
    EXPECT_EQ(in->size(), 0u);
  };
  expect(a.get(), {"X"});
  expect(b.get(), {"X", "Y"});
  expect(c.get(), {"Y"});
}

// A message published by another thread reaches a waiter that spins, and one that blocks.
TEST(Bus, InProcessWaiterGetsAMessageFromAnotherThreadWithAndWithoutSpin) {
  for (int spin_us : {0, 500}) {
    Bus bus("memq://?spin_us=" + std::to_string(spin_us));
    auto in = bus.Subscribe({"A"});
    std::thread t([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      const uint8_t x = 42;
      bus.Publish("A", &x, 1);
    });
    auto m = in->Pop(std::chrono::milliseconds(5000));
    t.join();
    ASSERT_TRUE(m) << "spin " << spin_us;
    EXPECT_EQ(m->data, std::vector<uint8_t>{42});
  }
}

// Handle-with-timeout: with nothing on the bus, Pop returns nullopt at its timeout, not
// earlier and not much later (the slack allows for a busy shared machine), whatever the spin
// (a spin longer than the timeout is cut at the timeout).
TEST(Bus, PopReturnsWithinItsTimeoutWhenNothingArrives) {
  using Clock = std::chrono::steady_clock;
  for (int spin_us : {0, 200, 10000}) {
    for (const std::string url : {"memq://", "udpm://239.255.76.67:7667?ttl=0"}) {
      std::unique_ptr<Bus> bus;
      try {
        bus = std::make_unique<Bus>(url);
      } catch (const std::runtime_error& e) {
        ASSERT_EQ(url.rfind("udpm", 0), 0u) << e.what();
        continue;  // no multicast here: memq alone
      }
      bus->SetSpin(std::chrono::microseconds(spin_us));
      auto in = bus->Subscribe({"NOTHING_EVER"});
      const auto t0 = Clock::now();
      EXPECT_FALSE(in->Pop(std::chrono::milliseconds(30)));
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      EXPECT_GE(ms, 30.0) << url << " spin " << spin_us;
      EXPECT_LT(ms, 130.0) << url << " spin " << spin_us;
    }
  }
}

// Over udpm the waiting threads read LCM themselves (one at a time): two threads waiting on
// two inboxes of one bus both get every message of their channel, in order, byte for byte.
// Skipped where this network namespace has no multicast route.
TEST(Bus, UdpmWaitersOnOneBusEachGetTheirMessagesInOrder) {
  const std::string url = "udpm://239.255.76.67:7681?ttl=0&recv_buf_size=8388608&spin_us=20";
  std::unique_ptr<Bus> rx, tx;
  try {
    rx = std::make_unique<Bus>(url);
    tx = std::make_unique<Bus>(url);
    const uint8_t probe = 0;
    tx->Publish("GLEB_BUSTEST_PROBE", &probe, 1);
  } catch (const std::runtime_error& e) {
    GTEST_SKIP() << "no udpm here: " << e.what();
  }
  EXPECT_FALSE(rx->in_process());
  auto a = rx->Subscribe({"GLEB_BUSTEST_A"});
  auto b = rx->Subscribe({"GLEB_BUSTEST_B"});
  constexpr int kN = 200;
  auto consume = [](Inbox* in, int* got) {
    for (int i = 0; i < kN; ++i) {
      auto m = in->Pop(std::chrono::milliseconds(3000));
      if (!m || m->data.size() != 3 || m->data[0] != static_cast<uint8_t>(i)) return;
      ++*got;
    }
  };
  int got_a = 0, got_b = 0;
  std::thread ta(consume, a.get(), &got_a), tb(consume, b.get(), &got_b);
  for (int i = 0; i < kN; ++i) {
    const uint8_t x[3] = {static_cast<uint8_t>(i), 1, 2};
    tx->Publish("GLEB_BUSTEST_A", x, 3);
    tx->Publish("GLEB_BUSTEST_B", x, 3);
    if (i % 20 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));  // no burst loss
  }
  ta.join();
  tb.join();
  EXPECT_EQ(got_a, kN);
  EXPECT_EQ(got_b, kN);
}

// An Inbox may outlive its Bus: a wait on it still ends at its timeout.
TEST(Bus, InboxThatOutlivesItsBusStillTimesOut) {
  std::shared_ptr<Inbox> in;
  {
    Bus bus("memq://");
    in = bus.Subscribe({"A"});
  }
  EXPECT_FALSE(in->Pop(std::chrono::milliseconds(10)));
}

TEST(Bus, SpinComesFromTheUrlAndIsValidated) {
  EXPECT_EQ(Bus("memq://?spin_us=20").spin(), std::chrono::microseconds(20));
  EXPECT_EQ(Bus("memq://").spin(), kDefaultSpinMemq);
  try {
    Bus("memq://?spin_us=abc");
    FAIL() << "spin_us=abc accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("spin_us = 'abc'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Bus("memq://?spin_us=20001"), std::runtime_error);
  EXPECT_THROW(Bus("memq://?spin_us=-1"), std::runtime_error);
  Bus bus("memq://");
  EXPECT_THROW(bus.SetSpin(std::chrono::microseconds(kMaxSpin.count() + 1)), std::runtime_error);
}

TEST(Bus, RefusesUrlsThatLeaveTheMachine) {
  EXPECT_THROW(Bus("udpm://239.255.76.67:7667"), std::runtime_error);
  EXPECT_THROW(Bus("tcpq://1.2.3.4:7700"), std::runtime_error);
  EXPECT_THROW(Bus("udpm://239.255.76.67:7667?ttl=00"), std::runtime_error);
  EXPECT_THROW(Bus("udpm://239.255.76.67:7667?ttl=2&iface=lo"), std::runtime_error);
  EXPECT_THROW(Bus("udpm://239.255.76.67:7667?ttl=0&iface=lo"), std::runtime_error);
  // ttl=1 (multi-host, docs/multihost.md) only with the interface named, and only when the
  // kernel's route for the group uses it: never the default route by accident.
  const auto what = [](const std::string& url) {
    try {
      Bus::Check(url);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(what("udpm://239.255.76.67:7667?ttl=1").find("needs iface=NAME"), std::string::npos);
  const std::string no_if = what("udpm://239.255.76.67:7667?ttl=1&iface=gleb_none0");
  EXPECT_NE(no_if.find("route"), std::string::npos) << no_if;
  EXPECT_EQ(what("udpm://239.255.76.67:7667?ttl=0&spin_us=5"), "accepted");
  // LCM splits options on ',' and '&' and takes the last value: every key once, known keys
  // only, or a second ttl would pass the check and reach LCM.
  EXPECT_NE(what("udpm://239.255.76.67:7667?ttl=0&ttl=5").find("'ttl' given twice"),
            std::string::npos);
  EXPECT_NE(
      what("udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608,ttl=9").find("'ttl' given twice"),
      std::string::npos);
  EXPECT_NE(what("udpm://239.255.76.67:7667?ttl=0&mc_ttl=3").find("option 'mc_ttl' is not allowed"),
            std::string::npos);
  EXPECT_EQ(what("udpm://239.255.76.67:7667?ttl=0,recv_buf_size=8388608"), "accepted");
}

TEST(Bus, ChannelNamesAreNamespacedByRun) {
  EXPECT_EQ(Channel("run1", "STEP"), "GLEB_run1_STEP");
  EXPECT_NE(Channel("run1", "STEP"), Channel("run2", "STEP"));
}

}  // namespace
}  // namespace gleb
