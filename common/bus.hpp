#pragma once
/// The only transport: LCM. One Bus per process (or one shared by all node threads in the
/// in-process mode, on memq://). A dispatch thread drains LCM and fans messages out to
/// per-node Inboxes, so every node can wait on its own queue with a timeout (Drake's
/// DrakeLcmInterface pattern). LCM queues are unlimited (setQueueCapacity(0)); loss in the
/// kernel is handled by the protocol (re-requests), see docs/protocol.md.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace gleb {

struct BusMessage {
  std::string channel;
  std::vector<uint8_t> data;
};

/// A queue of messages on a set of channels, in arrival order.
class Inbox {
 public:
  /// Waits at most `timeout` for a message; nullopt on timeout.
  std::optional<BusMessage> Pop(std::chrono::milliseconds timeout);
  void Push(BusMessage m);
  size_t size() const;

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<BusMessage> q_;
};

class Bus {
 public:
  /// url: "memq://" or "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608".
  /// Throws std::runtime_error if LCM cannot start or the URL is not allowed (udpm needs ttl=0).
  explicit Bus(const std::string& url);
  ~Bus();
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  /// Subscribes an Inbox to exact channel names.
  std::shared_ptr<Inbox> Subscribe(const std::vector<std::string>& channels);
  void Publish(const std::string& channel, const uint8_t* data, size_t n);

  template <class T>
  void Publish(const std::string& channel, const T& msg) {
    std::lock_guard<std::mutex> lk(pub_mu_);
    const int n = msg.getEncodedSize();
    if (buf_.size() < static_cast<size_t>(n)) buf_.resize(n);
    msg.encode(buf_.data(), 0, n);
    PublishLocked(channel, buf_.data(), static_cast<size_t>(n));
  }
  const std::string& url() const { return url_; }

  /// Fault injection for tests: messages for which `drop(channel, n)` is true (n counts the
  /// messages published so far) are not sent, as if the network had lost them.
  void SetDropFilter(std::function<bool(const std::string&, int64_t)> drop) {
    std::lock_guard<std::mutex> lk(pub_mu_);
    drop_ = std::move(drop);
  }

 private:
  void PublishLocked(const std::string& channel, const uint8_t* data, size_t n);
  void OnMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  static void Trampoline(const lcm::ReceiveBuffer* rbuf, const std::string& channel, Bus* self);
  std::string url_;
  lcm::LCM lcm_;
  std::mutex pub_mu_;
  std::vector<uint8_t> buf_;
  std::function<bool(const std::string&, int64_t)> drop_;
  int64_t published_ = 0;
  std::mutex sub_mu_;
  std::vector<std::pair<std::string, std::weak_ptr<Inbox>>> routes_;
  std::atomic<bool> running_{true};
  std::thread thread_;
};

/// Decodes an LCM message; false if the bytes do not decode (malformed).
template <class T>
bool Decode(const BusMessage& m, T* out) {
  return out->decode(m.data.data(), 0, static_cast<int>(m.data.size())) ==
         static_cast<int>(m.data.size());
}

/// Channel names of a run: "GLEB_<run_id>_<NAME>" (LCM allows 63 characters).
std::string Channel(const std::string& run_id, const char* name);

}  // namespace gleb
