#include "common/bus.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <openssl/core_names.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/params.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

namespace gleb {

namespace {
using Clock = std::chrono::steady_clock;
/// The watchdog drains LCM when nobody has read it for this long (a node busy computing).
constexpr auto kWatchdogPeriod = std::chrono::milliseconds(5);
/// A waiter that is not the reader re-checks at least this often whether it may read.
constexpr auto kFollowerSlice = std::chrono::microseconds(200);

/// The URL's options as LCM reads them (lcm_parse_url: "key=value" split on ',' and '&', a
/// later value replacing an earlier one), checked: each key once, and only the keys we know,
/// so that nothing reaches LCM that the checks here did not see (a second ttl, say).
std::map<std::string, std::string> UrlOptions(const std::string& url) {
  static const std::set<std::string> kKnown = {"ttl",           "recv_buf_size", "iface",
                                               "spin_us",       "fault_loss",    "fault_dup",
                                               "fault_reorder", "fault_seed"};
  std::map<std::string, std::string> out;
  const size_t q = url.find('?');
  if (q == std::string::npos) return out;
  size_t b = q + 1;
  while (b <= url.size()) {
    size_t e = url.find_first_of(",&", b);
    if (e == std::string::npos) e = url.size();
    const std::string opt = url.substr(b, e - b);
    b = e + 1;
    if (opt.empty()) continue;
    const size_t eq = opt.find('=');
    const std::string k = opt.substr(0, eq), v = eq == std::string::npos ? "" : opt.substr(eq + 1);
    if (!kKnown.count(k))
      throw std::runtime_error("bus URL '" + url + "': option '" + k +
                               "' is not allowed (known: ttl, recv_buf_size, iface, spin_us, "
                               "fault_loss, fault_dup, fault_reorder, fault_seed)");
    if (!out.emplace(k, v).second)
      throw std::runtime_error("bus URL '" + url + "': option '" + k + "' given twice");
  }
  return out;
}

/// The interface the kernel sends multicast to `group` out of (its route), or throws.
std::string MulticastRouteInterface(const std::string& url, const std::string& group, int port) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error("bus URL '" + url + "': no UDP socket");
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<uint16_t>(port));
  if (inet_pton(AF_INET, group.c_str(), &to.sin_addr) != 1) {
    close(fd);
    throw std::runtime_error("bus URL '" + url + "': '" + group + "' is not an IPv4 address");
  }
  // connect() on UDP sends nothing: it only asks the routing table for the source address.
  if (connect(fd, reinterpret_cast<sockaddr*>(&to), sizeof to) != 0) {
    const std::string err = std::strerror(errno);
    close(fd);
    throw std::runtime_error("bus URL '" + url + "': this host has no route for multicast to " +
                             group + " (" + err +
                             "): add one on the interface of the run, e.g. `ip route add "
                             "224.0.0.0/4 dev IFACE` (docs/multihost.md)");
  }
  sockaddr_in src{};
  socklen_t len = sizeof src;
  getsockname(fd, reinterpret_cast<sockaddr*>(&src), &len);
  close(fd);
  ifaddrs* ifs = nullptr;
  if (getifaddrs(&ifs) != 0) throw std::runtime_error("bus URL '" + url + "': getifaddrs failed");
  std::string name;
  for (ifaddrs* i = ifs; i; i = i->ifa_next)
    if (i->ifa_addr && i->ifa_addr->sa_family == AF_INET &&
        reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr.s_addr == src.sin_addr.s_addr) {
      name = i->ifa_name;
      break;
    }
  freeifaddrs(ifs);
  char a[INET_ADDRSTRLEN] = "?";
  inet_ntop(AF_INET, &src.sin_addr, a, sizeof a);
  return name.empty() ? std::string("(no interface has ") + a + ")" : name;
}

void CheckUrl(const std::string& url) {
  if (url.rfind("memq://", 0) == 0) return;
  if (url.rfind("udpm://", 0) != 0)
    throw std::runtime_error("bus URL '" + url +
                             "' is not allowed: use memq://, udpm://...?ttl=0 (one host) or "
                             "udpm://...?ttl=1&iface=NAME (hosts on one LAN, docs/multihost.md)");
  const auto opts = UrlOptions(url);
  const auto get = [&](const char* k) {
    const auto i = opts.find(k);
    return i == opts.end() ? std::string() : i->second;
  };
  const std::string ttl = get("ttl"), iface = get("iface");
  if (ttl == "0") {
    if (!iface.empty())
      throw std::runtime_error("bus URL '" + url +
                               "': iface is for ttl=1 (multi-host); ttl=0 stays on this host");
    return;
  }
  if (ttl != "1")
    throw std::runtime_error("bus URL '" + url + "' is not allowed: udpm must carry ttl=0 " +
                             "(traffic stays on this machine) or ttl=1 with iface=NAME (one " +
                             "LAN, never beyond a router)");
  if (iface.empty())
    throw std::runtime_error("bus URL '" + url +
                             "' is not allowed: ttl=1 needs iface=NAME, the interface the run's "
                             "multicast must go out on (so that it never takes the default "
                             "route by accident; docs/multihost.md)");
  // udpm://GROUP:PORT?...
  const std::string hp = url.substr(7, url.find('?') - 7);
  const size_t colon = hp.rfind(':');
  const std::string group = hp.substr(0, colon);
  int port = 7667;
  if (colon != std::string::npos) port = std::atoi(hp.c_str() + colon + 1);
  // The most specific route of the main table for the group: the default route (mask 0)
  // is refused, a multicast route must be set on purpose.
  {
    in_addr g{};
    if (inet_pton(AF_INET, group.c_str(), &g) != 1 || (ntohl(g.s_addr) >> 28) != 14)
      throw std::runtime_error("bus URL '" + url + "': '" + group +
                               "' is not an IPv4 multicast group (224.0.0.0 to 239.255.255.255)");
    std::ifstream rt("/proc/net/route");
    std::string line, dev, best_dev;
    std::getline(rt, line);  // header
    int best = -1;
    for (int n = 0; n < 100000 && std::getline(rt, line); ++n) {
      std::istringstream in(line);
      unsigned long dst = 0, gw = 0, flags = 0, ref = 0, use = 0, metric = 0, mask = 0;
      if (!(in >> dev >> std::hex >> dst >> gw >> flags >> ref >> use >> metric >> mask)) continue;
      if ((g.s_addr & mask) != (dst & mask) || !(flags & 1)) continue;  // RTF_UP
      const int bits = __builtin_popcountl(mask);
      if (bits > best) best = bits, best_dev = dev;
    }
    if (best == 0)
      throw std::runtime_error("bus URL '" + url + "': multicast to " + group +
                               " would follow this host's default route (" + best_dev +
                               "): set a route for it on purpose, `ip route add 224.0.0.0/4 dev " +
                               iface + "` (docs/multihost.md)");
  }
  const std::string via = MulticastRouteInterface(url, group, port);
  if (via != iface)
    throw std::runtime_error("bus URL '" + url + "': multicast to " + group +
                             " leaves this host by " + via +
                             " (the kernel's route for it), not "
                             "iface=" +
                             iface + ": add `ip route add 224.0.0.0/4 dev " + iface +
                             "` or name the interface the route uses (docs/multihost.md)");
  const unsigned idx = if_nametoindex(iface.c_str());
  ifaddrs* ifs = nullptr;
  bool multicast = false;
  if (idx != 0 && getifaddrs(&ifs) == 0) {
    for (ifaddrs* i = ifs; i; i = i->ifa_next)
      if (iface == i->ifa_name && (i->ifa_flags & IFF_UP) && (i->ifa_flags & IFF_MULTICAST))
        multicast = true;
    freeifaddrs(ifs);
  }
  if (!multicast)
    throw std::runtime_error("bus URL '" + url + "': interface " + iface +
                             " is not up with multicast on this host");
}

void CheckSpin(std::chrono::microseconds spin, const std::string& where) {
  if (spin.count() < 0 || spin > kMaxSpin)
    throw std::runtime_error(where + ": spin_us = " + std::to_string(spin.count()) +
                             " is not allowed: use 0 (block at once) to " +
                             std::to_string(kMaxSpin.count()) + " microseconds");
}

/// Removes our own `spin_us=N` from the URL's options; returns the rest (what LCM sees).
std::string TakeSpin(const std::string& url, std::optional<std::chrono::microseconds>* spin,
                     BusFaults* faults) {
  const size_t q = url.find('?');
  if (q == std::string::npos) return url;
  std::string kept;
  size_t b = q + 1;
  while (b <= url.size()) {
    size_t e = url.find_first_of(",&", b);
    if (e == std::string::npos) e = url.size();
    const std::string opt = url.substr(b, e - b);
    if (opt.rfind("spin_us=", 0) == 0) {
      const std::string v = opt.substr(8);
      size_t used = 0;
      long long us = -1;
      try {
        us = std::stoll(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (v.empty() || used != v.size())
        throw std::runtime_error("bus URL '" + url + "': spin_us = '" + v +
                                 "' is not a whole number of microseconds (0 to " +
                                 std::to_string(kMaxSpin.count()) + ")");
      *spin = std::chrono::microseconds(us);
      CheckSpin(**spin, "bus URL '" + url + "'");
    } else if (opt.rfind("fault_", 0) == 0 && opt.find('=') != std::string::npos) {
      const std::string k = opt.substr(0, opt.find('=')), v = opt.substr(opt.find('=') + 1);
      double x = -1;
      size_t used = 0;
      try {
        x = std::stod(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      const bool seed = k == "fault_seed";
      if (v.empty() || used != v.size() || !(x >= 0) || (!seed && x > 0.5) ||
          (k != "fault_loss" && k != "fault_dup" && k != "fault_reorder" && !seed))
        throw std::runtime_error("bus URL '" + url + "': '" + opt +
                                 "' is not allowed: fault_loss, fault_dup, fault_reorder = a "
                                 "probability 0 to 0.5, fault_seed = a whole number");
      if (k == "fault_loss") faults->loss = x;
      if (k == "fault_dup") faults->dup = x;
      if (k == "fault_reorder") faults->reorder = x;
      if (seed) faults->seed = static_cast<uint64_t>(x);
    } else if (opt.rfind("iface=", 0) == 0) {
      // ours (checked by CheckUrl against the kernel's route); LCM follows the route
    } else if (!opt.empty()) {
      kept += (kept.empty() ? "" : "&") + opt;
    }
    b = e + 1;
  }
  return url.substr(0, q) + (kept.empty() ? "" : "?" + kept);
}
}  // namespace

void Bus::Check(const std::string& url) {
  CheckUrl(url);
  std::optional<std::chrono::microseconds> spin;
  BusFaults f;
  TakeSpin(url, &spin, &f);
}

/// HMAC-SHA256 with a fixed key, keyed once: OpenSSL's one-shot HMAC() fetches the digest
/// and keys a new context at every call (measured: +26 us per window of layer_159 over udpm),
/// this re-initialises one context per tag. Not thread-safe: one per user (the publishing
/// side under Bus::pub_mu_, the reading side under BusCore::read_mu).
class Hmac {
 public:
  explicit Hmac(const std::vector<uint8_t>& key) {
    mac_ = EVP_MAC_fetch(nullptr, "HMAC", nullptr);
    ctx_ = mac_ ? EVP_MAC_CTX_new(mac_) : nullptr;
    char digest[] = "SHA256";
    const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string("digest", digest, 0),
                                 OSSL_PARAM_construct_end()};
    if (!ctx_ || EVP_MAC_init(ctx_, key.data(), key.size(), params) != 1)
      throw std::runtime_error("HMAC-SHA256: OpenSSL could not set up the key");
  }
  ~Hmac() {
    EVP_MAC_CTX_free(ctx_);
    EVP_MAC_free(mac_);
  }
  Hmac(const Hmac&) = delete;
  Hmac& operator=(const Hmac&) = delete;
  /// The tag of `n` bytes on `channel`: HMAC-SHA256(key, bytes || channel || NUL).
  void Tag(const std::string& channel, const uint8_t* data, size_t n, uint8_t out[32]) {
    size_t len = 0;
    const unsigned char nul = 0;
    if (EVP_MAC_init(ctx_, nullptr, 0, nullptr) != 1 || EVP_MAC_update(ctx_, data, n) != 1 ||
        EVP_MAC_update(ctx_, reinterpret_cast<const unsigned char*>(channel.data()),
                       channel.size()) != 1 ||
        EVP_MAC_update(ctx_, &nul, 1) != 1 || EVP_MAC_final(ctx_, out, &len, 32) != 1 || len != 32)
      throw std::runtime_error("HMAC-SHA256 failed");
  }

 private:
  EVP_MAC* mac_ = nullptr;
  EVP_MAC_CTX* ctx_ = nullptr;
};

/// What the Bus and its Inboxes share (an Inbox may outlive its Bus: it then stops reading).
struct BusCore {
  std::unique_ptr<lcm::LCM> lcm;  ///< null on memq:// (the in-process bus); under read_mu
  bool reads_lcm = false;         ///< udpm: set before the first Subscribe, then constant
  std::atomic<int64_t> spin_ns{0};
  std::atomic<bool> open{true};
  /// Held by the one thread that reads LCM (a waiter in Pop, or the watchdog).
  std::mutex read_mu;
  std::atomic<int64_t> last_read_ns{0};
  std::mutex sub_mu;
  std::vector<std::pair<std::string, std::weak_ptr<Inbox>>> routes;
  /// With a key: the reading side's HMAC (under read_mu); null: no authentication.
  std::shared_ptr<Hmac> recv_mac;
  std::atomic<int64_t> rejected{0};

  /// True if some Inbox is subscribed to `channel` (other traffic, e.g. LCM's self-test
  /// message, is neither delivered nor counted).
  bool Routed(const std::string& channel) {
    std::lock_guard<std::mutex> lk(sub_mu);
    for (const auto& r : routes)
      if (r.first == channel) return true;
    return false;
  }

  /// Copies the bytes to every Inbox subscribed to `channel`, in subscription order.
  void Deliver(const std::string& channel, const uint8_t* p, size_t n) {
    std::lock_guard<std::mutex> lk(sub_mu);
    for (auto& [c, w] : routes) {
      if (c != channel) continue;
      if (auto inbox = w.lock()) inbox->Push(BusMessage{channel, std::vector<uint8_t>(p, p + n)});
    }
  }

  /// Reads LCM (read_mu held) until `self` has a message or the deadline: polls the LCM file
  /// descriptor without blocking until `spin_end`, then blocks in poll up to the deadline.
  void ReadUntil(const Inbox& self, Clock::time_point spin_end, Clock::time_point deadline) {
    const int fd = lcm->getFileno();
    while (self.n_.load(std::memory_order_acquire) == 0 && open.load()) {
      const auto now = Clock::now();
      if (now >= deadline) return;
      timespec ts{0, 0};
      if (now >= spin_end) {
        // Bounded also when the Bus closes meanwhile: wake at least every 20 ms.
        const auto left = std::min<Clock::duration>(deadline - now, std::chrono::milliseconds(20));
        const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
        ts.tv_sec = static_cast<time_t>(ns / 1000000000);
        ts.tv_nsec = static_cast<long>(ns % 1000000000);
      }
      pollfd p{fd, POLLIN, 0};
      if (ppoll(&p, 1, &ts, nullptr) > 0 && (p.revents & POLLIN))
        lcm->handle();
      else if (now < spin_end)
        std::this_thread::yield();  // spinning: let a node that has work run first
    }
  }

  /// Delivers whatever LCM holds, without waiting (read_mu held).
  void Drain() {
    const int fd = lcm->getFileno();
    for (;;) {
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, 0) <= 0 || !(p.revents & POLLIN)) return;
      lcm->handle();
    }
  }

  void MarkRead() {
    last_read_ns.store(
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
            .count());
  }
};

std::optional<BusMessage> Inbox::TryPop() {
  std::lock_guard<std::mutex> lk(mu_);
  if (q_.empty()) return std::nullopt;
  BusMessage m = std::move(q_.front());
  q_.pop_front();
  n_.store(q_.size(), std::memory_order_release);
  return m;
}

std::optional<BusMessage> Inbox::Pop(std::chrono::milliseconds timeout) {
  const auto start = Clock::now();
  const auto deadline = start + timeout;
  BusCore* core = core_.get();
  const auto spin_end =
      start + std::chrono::nanoseconds(core ? core->spin_ns.load(std::memory_order_relaxed) : 0);
  if (core && core->reads_lcm) {
    // LCM: read it ourselves if nobody else does; otherwise the reader delivers to us.
    for (;;) {
      if (auto m = TryPop()) return m;
      const auto now = Clock::now();
      if (now >= deadline || !core->open.load()) break;
      if (core->read_mu.try_lock()) {
        if (core->lcm) core->ReadUntil(*this, spin_end, deadline);
        core->MarkRead();
        core->read_mu.unlock();
        continue;
      }
      std::unique_lock<std::mutex> lk(mu_);
      cv_.wait_for(lk, std::min<Clock::duration>(deadline - now, kFollowerSlice),
                   [&] { return !q_.empty(); });
    }
    return TryPop();
  }
  // In process (or a plain queue): spin on the count, then block on the condition variable.
  while (n_.load(std::memory_order_acquire) == 0 && Clock::now() < spin_end)
    std::this_thread::yield();
  std::unique_lock<std::mutex> lk(mu_);
  if (!cv_.wait_until(lk, deadline, [&] { return !q_.empty(); })) return std::nullopt;
  BusMessage m = std::move(q_.front());
  q_.pop_front();
  n_.store(q_.size(), std::memory_order_release);
  return m;
}

void Inbox::Push(BusMessage m) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    q_.push_back(std::move(m));
    n_.store(q_.size(), std::memory_order_release);
  }
  cv_.notify_one();
}

size_t Inbox::size() const {
  std::lock_guard<std::mutex> lk(mu_);
  return q_.size();
}

namespace {
constexpr size_t kTag = 32;  // HMAC-SHA256

void Trampoline(const lcm::ReceiveBuffer* rbuf, const std::string& channel, BusCore* core) {
  const auto* p = static_cast<const uint8_t*>(rbuf->data);
  size_t n = rbuf->data_size;
  if (core->recv_mac) {  // read_mu is held: recv_mac is ours
    if (!core->Routed(channel)) return;
    uint8_t tag[kTag];
    const bool ok = n >= kTag && (core->recv_mac->Tag(channel, p, n - kTag, tag),
                                  CRYPTO_memcmp(tag, p + n - kTag, kTag) == 0);
    if (!ok) {
      core->rejected.fetch_add(1);
      return;
    }
    n -= kTag;
  }
  core->Deliver(channel, p, n);
}
}  // namespace

Bus::Bus(const std::string& url) : url_(url), core_(std::make_shared<BusCore>()) {
  CheckUrl(url);
  std::optional<std::chrono::microseconds> spin;
  const std::string lcm_url = TakeSpin(url, &spin, &faults_);
  // Each process its own fault stream (the nodes of one run share the URL).
  rng_ = faults_.seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(getpid());
  const bool memq = url.rfind("memq://", 0) == 0;
  SetSpin(spin.value_or(memq ? kDefaultSpinMemq : kDefaultSpinUdpm));
  if (memq) return;  // the in-process bus: Publish delivers, nothing to read
  core_->reads_lcm = true;
  core_->lcm = std::make_unique<lcm::LCM>(lcm_url);
  if (!core_->lcm->good()) throw std::runtime_error("LCM could not start on '" + url + "'");
  lcm::Subscription* s = core_->lcm->subscribeFunction(".*", &Trampoline, core_.get());
  if (s == nullptr) throw std::runtime_error("LCM subscribe failed on '" + url + "'");
  s->setQueueCapacity(0);  // unlimited: LCM's default of 30 drops silently (LCM_NOTES)
  core_->MarkRead();
  watchdog_ = std::thread([core = core_] {
    std::mutex m;
    std::condition_variable never;
    std::unique_lock<std::mutex> lk(m);
    while (core->open.load()) {
      never.wait_for(lk, kWatchdogPeriod);
      const auto idle = std::chrono::steady_clock::now().time_since_epoch() -
                        std::chrono::nanoseconds(core->last_read_ns.load());
      if (idle < kWatchdogPeriod || !core->read_mu.try_lock()) continue;
      core->Drain();
      core->MarkRead();
      core->read_mu.unlock();
    }
  });
}

Bus::~Bus() {
  core_->open = false;
  if (watchdog_.joinable()) watchdog_.join();
  // A reader in ReadUntil sees `open` within 20 ms; wait for it before LCM goes away.
  std::lock_guard<std::mutex> lk(core_->read_mu);
  core_->lcm.reset();
}

bool Bus::in_process() const { return !core_->reads_lcm; }

void Bus::SetKey(const std::vector<uint8_t>& key) {
  if (key.size() < 16)
    throw std::runtime_error("the run key has " + std::to_string(key.size()) +
                             " bytes: at least 16 are needed");
  if (!core_->reads_lcm) return;                   // in process: nothing to authenticate
  std::lock_guard<std::mutex> lk(core_->read_mu);  // no reader meanwhile
  std::lock_guard<std::mutex> pk(pub_mu_);
  core_->recv_mac = std::make_shared<Hmac>(key);
  pub_mac_ = std::make_shared<Hmac>(key);
}

int64_t Bus::rejected() const { return core_->rejected.load(); }

void Bus::SetSpin(std::chrono::microseconds spin) {
  CheckSpin(spin, "Bus::SetSpin");
  core_->spin_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(spin).count();
}

std::chrono::microseconds Bus::spin() const {
  return std::chrono::duration_cast<std::chrono::microseconds>(
      std::chrono::nanoseconds(core_->spin_ns.load()));
}

std::shared_ptr<Inbox> Bus::Subscribe(const std::vector<std::string>& channels) {
  auto inbox = std::make_shared<Inbox>();
  inbox->core_ = core_;
  std::lock_guard<std::mutex> lk(core_->sub_mu);
  for (const auto& c : channels) core_->routes.emplace_back(c, inbox);
  return inbox;
}

void Bus::Publish(const std::string& channel, const uint8_t* data, size_t n) {
  std::lock_guard<std::mutex> lk(pub_mu_);
  PublishLocked(channel, data, n);
}

void Bus::PublishLocked(const std::string& channel, const uint8_t* data, size_t n) {
  if (drop_ && drop_(channel, published_++)) return;
  if (!faults_.any()) return SendLocked(channel, data, n);
  // splitmix64: a uniform number in [0, 1) per message.
  uint64_t z = (rng_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  const double u = static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  if (u < faults_.loss) {
    ++injected_;
    return;
  }
  if (u < faults_.loss + faults_.reorder && !holding_) {
    ++injected_;
    holding_ = true;
    held_channel_ = channel;
    held_.assign(data, data + n);
    return;
  }
  SendLocked(channel, data, n);
  if (u >= faults_.loss + faults_.reorder && u < faults_.loss + faults_.reorder + faults_.dup) {
    ++injected_;
    SendLocked(channel, data, n);
  }
  if (holding_) {
    holding_ = false;
    SendLocked(held_channel_, held_.data(), held_.size());
  }
}

void Bus::SendLocked(const std::string& channel, const uint8_t* data, size_t n) {
  if (n > (1u << 28)) throw std::runtime_error("message on " + channel + " exceeds LCM's 2^28 B");
  if (!core_->reads_lcm) {
    // In process: straight to the subscribed inboxes, in publish order (pub_mu_ is held).
    core_->Deliver(channel, data, n);
    return;
  }
  if (pub_mac_) {  // pub_mu_ is held: pub_mac_ and tagged_ are ours
    uint8_t tag[kTag];
    pub_mac_->Tag(channel, data, n, tag);
    tagged_.assign(data, data + n);
    tagged_.insert(tagged_.end(), tag, tag + kTag);
    data = tagged_.data();
    n = tagged_.size();
  }
  if (core_->lcm->publish(channel, data, static_cast<unsigned int>(n)) != 0)
    throw std::runtime_error("LCM publish failed on channel " + channel);
}

std::string Channel(const std::string& run_id, const char* name) {
  return "GLEB_" + run_id + "_" + name;
}

}  // namespace gleb
