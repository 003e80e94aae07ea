#pragma once
/// The only transport: LCM between processes, and an in-process bus of our own between the
/// threads of one process. One Bus per process (or one shared by all node threads in the
/// in-process mode). Every node waits on its own Inbox with a timeout (Drake's
/// DrakeLcmInterface pattern: publish bytes, subscribe, handle with a timeout).
///
/// - `memq://`: the in-process bus. Publish delivers the encoded bytes straight to the
///   subscribed Inboxes, in the publishing thread, in publish order: no LCM, no dispatch
///   thread, one wake-up per message (the waiting node). The bytes are those LCM would carry,
///   so in-process and multi-process runs are bitwise the same.
/// - `udpm://...?ttl=0`: LCM. The thread that waits in Inbox::Pop reads LCM itself (one reader
///   at a time; others wait for it to deliver to them), so a message costs no hand-off between
///   threads of ours. A watchdog thread drains LCM into the Inboxes when nobody has waited for
///   a while (a node busy computing), so LCM's own buffers never fill. LCM queues are
///   unlimited (setQueueCapacity(0)); loss in the kernel is handled by the protocol
///   (re-requests), see docs/protocol.md.
///
/// Before a wait blocks in the kernel it polls for a bounded spin (`spin_us` in the URL, or
/// SetSpin): cheaper wake-ups when the reply comes within microseconds. Every wait still ends
/// at its timeout. Defaults measured by bench/coupling.sh (kDefaultSpinUdpm, kDefaultSpinMemq).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "common/wire.hpp"

namespace gleb {

/// Default spin before a wait blocks, per transport (bench/coupling.sh on 2 cores with the 4
/// nodes of layer_159): over udpm any spin made a window slower (a spinning process takes the
/// CPU from the one it waits for), in one process 20 us (a yielding spin) made it faster.
inline constexpr std::chrono::microseconds kDefaultSpinUdpm{0};
inline constexpr std::chrono::microseconds kDefaultSpinMemq{20};
/// Largest spin allowed (URL `spin_us`, SetSpin).
inline constexpr std::chrono::microseconds kMaxSpin{10000};

struct BusMessage {
  std::string channel;
  std::vector<uint8_t> data;
};

struct BusCore;

/// A queue of messages on a set of channels, in arrival order.
class Inbox {
 public:
  Inbox() = default;
  /// Waits at most `timeout` for a message; nullopt on timeout. On a bus, the wait first
  /// spins for the bus's spin, then blocks.
  std::optional<BusMessage> Pop(std::chrono::milliseconds timeout);
  void Push(BusMessage m);
  size_t size() const;

 private:
  friend class Bus;
  friend struct BusCore;
  std::optional<BusMessage> TryPop();
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<BusMessage> q_;
  std::atomic<size_t> n_{0};       ///< q_.size(), read without the lock while spinning
  std::shared_ptr<BusCore> core_;  ///< the bus it is subscribed on (null: a plain queue)
};

/// Network faults a bus injects into what it publishes (tests/faults): URL options
/// `fault_loss=p`, `fault_dup=p`, `fault_reorder=p` (probabilities per message, 0 to 0.5) and
/// `fault_seed=N`, ours like spin_us (LCM never sees them). A lost message is not sent; a
/// duplicated one is sent twice; a reordered one is held and sent after the next one.
struct BusFaults {
  double loss = 0, dup = 0, reorder = 0;
  uint64_t seed = 0;
  bool any() const { return loss > 0 || dup > 0 || reorder > 0; }
};

class Bus {
 public:
  /// url: "memq://" (in process) or "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608";
  /// either may carry `spin_us=N` (0..10000, e.g. "memq://?spin_us=20"), which is ours and not
  /// passed to LCM. Throws std::runtime_error if LCM cannot start or the URL is not allowed
  /// (udpm needs ttl=0, or ttl=1 with `iface=NAME`: the interface the kernel's route for the
  /// group must use, checked here; docs/multihost.md).
  explicit Bus(const std::string& url);
  /// Checks a URL as the constructor does (options, the multicast route), opening nothing;
  /// throws std::runtime_error naming what is not allowed.
  static void Check(const std::string& url);
  ~Bus();
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  /// Subscribes an Inbox to exact channel names.
  std::shared_ptr<Inbox> Subscribe(const std::vector<std::string>& channels);
  void Publish(const std::string& channel, const uint8_t* data, size_t n);

  /// Encodes and publishes msg; throws (CheckOutgoing) rather than send what no receiver
  /// would accept, e.g. a NaN: the node that computed it fails, naming the field.
  template <class T>
  void Publish(const std::string& channel, const T& msg);
  /// Authenticates this bus's LCM traffic (docs/protocol.md, "Authentication"): every message
  /// published carries a 32-byte HMAC-SHA256 tag of its bytes and channel under `key`, and
  /// every message received without a valid tag is dropped before any node sees it, and
  /// counted (rejected()). Call before the first message. No effect on memq:// (in process:
  /// nothing crosses a network). Throws std::runtime_error for a key under 16 bytes.
  void SetKey(const std::vector<uint8_t>& key);
  /// Messages this bus dropped for a missing or wrong tag (with a key set).
  int64_t rejected() const;
  /// The URL as given (with `spin_us` if it had one).
  const std::string& url() const { return url_; }
  /// True for memq:// (delivery in the publishing thread, no LCM).
  bool in_process() const;

  /// The bounded spin of every wait on this bus before it blocks (0: block at once).
  /// Throws std::runtime_error outside 0..kMaxSpin.
  void SetSpin(std::chrono::microseconds spin);
  std::chrono::microseconds spin() const;

  /// The faults this bus injects (URL options), and how many messages they have hit.
  const BusFaults& faults() const { return faults_; }
  int64_t injected() const { return injected_; }

  /// Fault injection for tests: messages for which `drop(channel, n)` is true (n counts the
  /// messages published so far) are not sent, as if the network had lost them.
  void SetDropFilter(std::function<bool(const std::string&, int64_t)> drop) {
    std::lock_guard<std::mutex> lk(pub_mu_);
    drop_ = std::move(drop);
  }

 private:
  void PublishLocked(const std::string& channel, const uint8_t* data, size_t n);
  void SendLocked(const std::string& channel, const uint8_t* data, size_t n);
  BusFaults faults_;
  uint64_t rng_ = 0;  ///< splitmix64 state (under pub_mu_)
  std::string held_channel_;
  std::vector<uint8_t> held_;  ///< a message held back by fault_reorder (under pub_mu_)
  bool holding_ = false;
  std::string url_;
  std::shared_ptr<BusCore> core_;
  std::mutex pub_mu_;
  std::vector<uint8_t> buf_;
  std::vector<uint8_t> tagged_;          ///< a published message with its tag (under pub_mu_)
  std::shared_ptr<class Hmac> pub_mac_;  ///< with a key: the publishing side's HMAC
  std::function<bool(const std::string&, int64_t)> drop_;
  int64_t published_ = 0;
  int64_t injected_ = 0;
  std::thread watchdog_;
};

/// Decodes an LCM message; false if the bytes are not a well-formed T (wire::Check: sizes,
/// string lengths, finite numbers, exact length), with the reason in `why`. No input makes it
/// throw or allocate more than the datagram's size implies.
template <class T>
bool Decode(const BusMessage& m, T* out, std::string* why = nullptr) {
  std::string w = wire::Check(T::getTypeName(), T::getHash(), m.data.data(), m.data.size());
  if (w.empty()) {
    try {
      if (out->decode(m.data.data(), 0, static_cast<int>(m.data.size())) ==
          static_cast<int>(m.data.size()))
        return true;
      w = "LCM's decoder refused it";
    } catch (const std::exception& e) {
      w = std::string("LCM's decoder threw: ") + e.what();
    }
  }
  if (why) *why = std::move(w);
  return false;
}

/// Throws std::runtime_error naming the type, channel and field if the encoded bytes of a T
/// would be refused by every receiver (wire::Check): nodes check what they send.
template <class T>
void CheckOutgoing(const std::string& channel, const uint8_t* data, size_t n) {
  const std::string w = wire::Check(T::getTypeName(), T::getHash(), data, n);
  if (!w.empty())
    throw std::runtime_error("refusing to send a " + std::string(T::getTypeName()) + " on " +
                             channel + ": " + w);
}

template <class T>
void Bus::Publish(const std::string& channel, const T& msg) {
  std::lock_guard<std::mutex> lk(pub_mu_);
  const int n = msg.getEncodedSize();
  if (buf_.size() < static_cast<size_t>(n)) buf_.resize(n);
  msg.encode(buf_.data(), 0, n);
  CheckOutgoing<T>(channel, buf_.data(), static_cast<size_t>(n));
  PublishLocked(channel, buf_.data(), static_cast<size_t>(n));
}

/// Channel names of a run: "GLEB_<run_id>_<NAME>" (LCM allows 63 characters).
std::string Channel(const std::string& run_id, const char* name);

}  // namespace gleb
