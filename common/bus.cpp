#include "common/bus.hpp"

#include <stdexcept>

namespace gleb {

std::optional<BusMessage> Inbox::Pop(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lk(mu_);
  if (!cv_.wait_for(lk, timeout, [&] { return !q_.empty(); })) return std::nullopt;
  BusMessage m = std::move(q_.front());
  q_.pop_front();
  return m;
}

void Inbox::Push(BusMessage m) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    q_.push_back(std::move(m));
  }
  cv_.notify_one();
}

size_t Inbox::size() const {
  std::lock_guard<std::mutex> lk(mu_);
  return q_.size();
}

namespace {
void CheckUrl(const std::string& url) {
  if (url.rfind("memq://", 0) == 0) return;
  if (url.rfind("udpm://", 0) == 0) {
    if (url.find("ttl=0") == std::string::npos)
      throw std::runtime_error("bus URL '" + url +
                               "' is not allowed: udpm must carry ttl=0 (traffic stays on "
                               "this machine)");
    return;
  }
  throw std::runtime_error("bus URL '" + url + "' is not allowed: use memq:// or udpm://...?ttl=0");
}
}  // namespace

Bus::Bus(const std::string& url) : url_(url), lcm_((CheckUrl(url), url)) {
  if (!lcm_.good()) throw std::runtime_error("LCM could not start on '" + url + "'");
  lcm::Subscription* s = lcm_.subscribeFunction(".*", &Bus::Trampoline, this);
  if (s == nullptr) throw std::runtime_error("LCM subscribe failed on '" + url + "'");
  s->setQueueCapacity(0);  // unlimited: LCM's default of 30 drops silently (LCM_NOTES)
  thread_ = std::thread([this] {
    while (running_.load()) lcm_.handleTimeout(20);
  });
}

Bus::~Bus() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}

void Bus::Trampoline(const lcm::ReceiveBuffer* rbuf, const std::string& channel, Bus* self) {
  self->OnMessage(rbuf, channel);
}

std::shared_ptr<Inbox> Bus::Subscribe(const std::vector<std::string>& channels) {
  auto inbox = std::make_shared<Inbox>();
  std::lock_guard<std::mutex> lk(sub_mu_);
  for (const auto& c : channels) routes_.emplace_back(c, inbox);
  return inbox;
}

void Bus::Publish(const std::string& channel, const uint8_t* data, size_t n) {
  std::lock_guard<std::mutex> lk(pub_mu_);
  PublishLocked(channel, data, n);
}

void Bus::PublishLocked(const std::string& channel, const uint8_t* data, size_t n) {
  if (drop_ && drop_(channel, published_++)) return;
  if (n > (1u << 28)) throw std::runtime_error("message on " + channel + " exceeds LCM's 2^28 B");
  if (lcm_.publish(channel, data, static_cast<unsigned int>(n)) != 0)
    throw std::runtime_error("LCM publish failed on channel " + channel);
}

void Bus::OnMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  const auto* p = static_cast<const uint8_t*>(rbuf->data);
  std::lock_guard<std::mutex> lk(sub_mu_);
  for (auto& [c, w] : routes_) {
    if (c != channel) continue;
    if (auto inbox = w.lock())
      inbox->Push(BusMessage{channel, std::vector<uint8_t>(p, p + rbuf->data_size)});
  }
}

std::string Channel(const std::string& run_id, const char* name) {
  return "GLEB_" + run_id + "_" + name;
}

}  // namespace gleb
