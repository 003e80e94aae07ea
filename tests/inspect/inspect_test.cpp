// gleb_inspect on a constructed LCM log: counts, sizes, rates, step drops and repeats.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "gleb/step_cmd_t.hpp"

namespace {

struct Result {
  int rc;
  std::string out;
};

Result Inspect(const std::string& args) {
  const std::string cmd = std::string(GLEB_INSPECT) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {-1, ""};
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

/// The JSON line of one channel (gleb_inspect prints one channel object per line).
std::string ChannelLine(const std::string& json, const std::string& channel) {
  const size_t at = json.find("{\"channel\":\"" + channel + "\"");
  if (at == std::string::npos) return "";
  return json.substr(at, json.find('\n', at) - at);
}

std::vector<uint8_t> Raw(int64_t step, size_t size) {
  std::vector<uint8_t> b(size, 0xAB);
  for (int i = 0; i < 8; ++i) b[i] = 0;  // fingerprint of no gleb type
  for (int i = 0; i < 8; ++i) b[8 + i] = static_cast<uint8_t>(uint64_t(step) >> (56 - 8 * i));
  return b;
}

class InspectTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("gleb_inspect_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    log_ = (dir_ / "test.lcmlog").string();
    lcm::LogFile f(log_, "w");
    ASSERT_TRUE(f.good());
    int64_t t = 1'000'000;  // us
    auto write = [&](const std::string& ch, std::vector<uint8_t> data) {
      lcm::LogEvent e{};
      e.timestamp = t;
      e.channel = ch;
      e.datalen = static_cast<int32_t>(data.size());
      e.data = data.data();
      ASSERT_EQ(f.writeEvent(&e), 0);
      t += 100'000;
    };
    // STEP: real step_cmd_t messages, steps with gaps 4, 5, 8 and three resends.
    for (int64_t s : {0, 1, 2, 2, 3, 6, 7, 7, 7, 9}) {
      gleb::step_cmd_t m{};
      m.step = s;
      m.run_id = "t";
      m.action = gleb::step_cmd_t::ACTION_STEP;
      std::vector<uint8_t> b(m.getEncodedSize());
      m.encode(b.data(), 0, static_cast<int>(b.size()));
      step_size_ = static_cast<int>(b.size());
      write("GLEB_t_STEP", b);
    }
    // RAW: sizes 16, 20, 30, 24; steps 10, 11, 13, 13 (12 missing, one repeat).
    write("GLEB_t_RAW", Raw(10, 16));
    write("GLEB_t_RAW", Raw(11, 20));
    write("GLEB_t_RAW", Raw(13, 30));
    write("GLEB_t_RAW", Raw(13, 24));
    // DEM: recorded every 50 steps, 150 lost.
    for (int64_t s : {0, 50, 100, 200}) write("GLEB_t_DEM", Raw(s, 40));
    // 18 events, 100 ms apart: the log spans 1.7 s.
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path dir_;
  std::string log_;
  int step_size_ = 0;
};

TEST_F(InspectTest, JsonCountsSizesAndDrops) {
  const Result r = Inspect("--log " + log_ + " --json");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("\"messages\":18,\"seconds\":1.7,"), std::string::npos) << r.out;

  const std::string step = ChannelLine(r.out, "GLEB_t_STEP");
  ASSERT_FALSE(step.empty()) << r.out;
  const std::string sz = std::to_string(step_size_);
  EXPECT_NE(step.find("\"type\":\"step_cmd_t\",\"count\":10,"), std::string::npos) << step;
  EXPECT_NE(step.find("\"size_min\":" + sz + ",\"size_mean\":" + sz + ",\"size_max\":" + sz),
            std::string::npos)
      << step;
  EXPECT_NE(step.find("\"first_step\":0,\"last_step\":9,\"distinct_steps\":7,\"stride\":1,"
                      "\"missing\":3,\"repeats\":3,"),
            std::string::npos)
      << step;

  const std::string raw = ChannelLine(r.out, "GLEB_t_RAW");
  EXPECT_NE(raw.find("\"type\":\"?\",\"count\":4,"), std::string::npos) << raw;
  EXPECT_NE(raw.find("\"size_min\":16,\"size_mean\":22.5,\"size_max\":30,"), std::string::npos)
      << raw;
  EXPECT_NE(raw.find("\"stride\":1,\"missing\":1,\"repeats\":1,\"no_step\":0"), std::string::npos)
      << raw;

  const std::string dem = ChannelLine(r.out, "GLEB_t_DEM");
  EXPECT_NE(dem.find("\"stride\":50,\"missing\":1,\"repeats\":0,"), std::string::npos) << dem;

  // Rate over the log's span: 10 messages in 1.7 s.
  char rate[64];
  std::snprintf(rate, sizeof rate, "\"rate_hz\":%.9g,", 10 / 1.7);
  EXPECT_NE(step.find(rate), std::string::npos) << step;

  // Sorted by channel name.
  EXPECT_LT(r.out.find("GLEB_t_DEM"), r.out.find("GLEB_t_RAW"));
  EXPECT_LT(r.out.find("GLEB_t_RAW"), r.out.find("GLEB_t_STEP"));
}

TEST_F(InspectTest, ForcedStride) {
  const Result r = Inspect("--log " + log_ + " --json --stride 1");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(ChannelLine(r.out, "GLEB_t_DEM").find("\"stride\":1,\"missing\":197,"),
            std::string::npos)
      << r.out;
}

TEST_F(InspectTest, TableStatesTheDropRule) {
  const Result r = Inspect("--log " + log_);
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("18 messages on 3 channels"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("drops are inferred"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("GLEB_t_STEP"), std::string::npos) << r.out;
}

TEST(InspectUrl, RefusesTrafficLeavingTheMachine) {
  for (const char* url : {"'udpm://239.255.76.67:7667?ttl=1'", "'udpm://239.255.76.67:7667'",
                          "'tcpq://localhost:7700'"}) {
    const Result r = Inspect(std::string("--url ") + url + " --seconds 0.1");
    EXPECT_EQ(r.rc, 1) << url << ": " << r.out;
    EXPECT_NE(r.out.find("not allowed"), std::string::npos) << r.out;
  }
}

TEST(InspectUrl, ListensOnMemq) {
  const Result r = Inspect("--url memq:// --seconds 0.1 --json");
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("\"mode\":\"live\",\"messages\":0,"), std::string::npos) << r.out;
}

TEST(InspectArgs, NeedsExactlyOneSource) {
  EXPECT_EQ(Inspect("").rc, 2);
  EXPECT_NE(Inspect("--log a --url memq://").rc, 0);  // CLI11: --log excludes --url
}

TEST(InspectArgs, MissingLogIsAnError) {
  const Result r = Inspect("--log /nonexistent/x.lcmlog");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.out.find("cannot open"), std::string::npos) << r.out;
}

}  // namespace
