#include "tests/conformance/harness.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <gleb/run_header_t.hpp>
#include <gleb/step_cmd_t.hpp>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "common/node_util.hpp"
#include "fem_node/node.hpp"
#include "launch/inprocess.hpp"

namespace gleb::conformance {

namespace fs = std::filesystem;

namespace {

const char* kUdpUrl = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608";

std::string Replace(std::string s, const std::string& a, const std::string& b) {
  const size_t p = s.find(a);
  if (p == std::string::npos) throw std::runtime_error("no '" + a + "' in the scene");
  return s.replace(p, a.size(), b);
}

/// This process's scene files; removed when the test program ends.
fs::path TempDir() {
  struct Dir {
    fs::path path = fs::temp_directory_path() / ("gleb_conformance_" + std::to_string(getpid()));
    ~Dir() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  };
  static Dir d;
  fs::create_directories(d.path);
  return d.path;
}

int Counter() {
  static std::atomic<int> n{0};
  return n++;
}

}  // namespace

Config ConfigFor(const std::string& implementation) {
  return implementation == "central-difference" ? Config::kExplicit : Config::kImplicit;
}

std::string SceneText(const SceneOptions& o) {
  std::string t = ReadTextFile(std::string(GLEB_SOURCE_DIR) + "/scenes/validation_soft.toml");
  t = Replace(t, "name = \"validation_soft\"", "name = \"" + o.tag + "\"");
  t = Replace(t, "implementation = \"galerkin-newmark\"",
              "implementation = \"" + o.implementation + "\"");
  t = Replace(t, "timeout_ms = 1000", "timeout_ms = " + std::to_string(o.timeout_ms));
  t = Replace(
      t, "max_tries = 8",
      "max_tries = " + std::to_string(o.max_tries) + "\nhorizon = " + std::to_string(o.horizon));
  // The fem_node reads no output settings; no logger is part of these runs.
  t = Replace(t, "file = \"out/validation_soft.h5\"", "enabled = false");
  if (o.config == Config::kImplicit) {
    t = Replace(t, "duration = 1.0", "duration = 0.02");  // 1000 windows of 2e-5 s
  } else {
    // Central difference: critical step 6.38e-7 s for this beam; the serial scheme (no
    // compliance); 2000 windows of 5e-7 s.
    t = Replace(t, "duration = 1.0", "duration = 0.001");
    t = Replace(t, "scheme = \"serial-compliant\"", "scheme = \"serial\"");
    t = Replace(t, "window = 2e-5", "window = 5e-7");
    t = Replace(t, "dt = 2e-5", "dt = 5e-7");
  }
  if (!o.scheme.empty())
    t = Replace(
        t, o.config == Config::kImplicit ? "scheme = \"serial-compliant\"" : "scheme = \"serial\"",
        "scheme = \"" + o.scheme + "\"");
  return t;
}

Scene MakeScene(const SceneOptions& o) {
  const fs::path p = TempDir() / (o.tag + "_" + std::to_string(Counter()) + ".toml");
  std::ofstream(p) << SceneText(o);
  return LoadScene(p.string());
}

namespace {

LoadRecord Record(Config c) {
  SceneOptions o;
  o.config = c;
  o.tag = c == Config::kImplicit ? "recimplicit" : "recexplicit";
  const Scene s = MakeScene(o);
  LoadRecord rec;
  rec.config = c;
  rec.window = s.window;
  rec.num_steps = s.num_steps;
  Bus bus("memq://");
  auto tap = bus.Subscribe({Channel(s.run_id, kContactLoad)});
  const int rc = RunInProcess(&bus, s, false);
  if (rc != 0) throw std::runtime_error("the recording run failed (" + std::to_string(rc) + ")");
  const int64_t max_messages = 10 * (rec.num_steps + 100);
  for (int64_t i = 0; i < max_messages; ++i) {
    auto m = tap->Pop(Millis(200));  // the run has ended: 200 ms of silence means all are in
    if (!m) break;
    contact_load_t l;
    if (!Decode(*m, &l)) throw std::runtime_error("recording: undecodable CONTACT_LOAD");
    auto [it, fresh] = rec.loads.emplace(l.step, l);
    if (!fresh && (it->second.force != l.force || it->second.moment != l.moment))
      throw std::runtime_error("recording: two different CONTACT_LOAD " + std::to_string(l.step));
  }
  for (int64_t k = -1; k < rec.num_steps; ++k)
    if (!rec.loads.count(k))
      throw std::runtime_error("recording: no CONTACT_LOAD " + std::to_string(k));
  return rec;
}

}  // namespace

const LoadRecord& RecordedLoads(Config c) {
  static std::mutex mu;
  static std::map<Config, LoadRecord> cache;
  std::lock_guard<std::mutex> lk(mu);
  auto it = cache.find(c);
  if (it == cache.end()) it = cache.emplace(c, Record(c)).first;
  return it->second;
}

// ---------------------------------------------------------------------------------------------

struct NodeUnderTest::Impl {
  // thread mode
  std::thread thread;
  std::mutex mu;
  std::condition_variable cv;
  std::optional<int> rc;
  // process mode
  pid_t pid = -1;
};

bool NodeUnderTest::ProcessMode() {
  const char* e = std::getenv("GLEB_FEM_NODE");
  return e != nullptr && *e != '\0';
}

std::string NodeUnderTest::Describe() {
  return ProcessMode() ? std::string("process ") + std::getenv("GLEB_FEM_NODE") + " on udpm"
                       : std::string("built-in RunFemNode thread on memq://");
}

NodeUnderTest::NodeUnderTest(const Scene& scene)
    : impl_(std::make_unique<Impl>()), scene_(scene), started_(Clock::now()) {
  if (!ProcessMode()) {
    bus_ = std::make_unique<Bus>("memq://");
    Bus* b = bus_.get();
    Impl* im = impl_.get();
    started_ = Clock::now();
    im->thread = std::thread([b, im, &scene] {
      int rc;
      try {
        rc = fem::RunFemNode(b, scene);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "[conformance] RunFemNode threw: %s\n", e.what());
        rc = 1;
      }
      std::lock_guard<std::mutex> lk(im->mu);
      im->rc = rc;
      im->cv.notify_all();
    });
    return;
  }
  if (!std::getenv("GLEB_IN_NETNS"))
    throw std::runtime_error(
        "GLEB_FEM_NODE is set but the suite is not inside a private network namespace "
        "(GLEB_IN_NETNS unset): see tests/conformance/README.md");
  bus_ = std::make_unique<Bus>(kUdpUrl);
  const std::string exe = std::getenv("GLEB_FEM_NODE");
  std::vector<std::string> args = {exe, "--scene", scene.path, "--url", kUdpUrl};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  started_ = Clock::now();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  impl_->pid = pid;
}

double NodeUnderTest::Age() const {
  return std::chrono::duration<double>(Clock::now() - started_).count();
}

std::optional<int> NodeUnderTest::WaitExit(Millis timeout) {
  if (impl_->pid < 0) {
    std::unique_lock<std::mutex> lk(impl_->mu);
    impl_->cv.wait_for(lk, timeout, [&] { return impl_->rc.has_value(); });
    return impl_->rc;
  }
  if (impl_->rc) return impl_->rc;
  const auto deadline = Clock::now() + timeout;
  for (;;) {  // bounded by the deadline
    int st = 0;
    const pid_t r = waitpid(impl_->pid, &st, WNOHANG);
    if (r == impl_->pid) {
      impl_->rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      return impl_->rc;
    }
    if (r < 0) {
      impl_->rc = -1;
      return impl_->rc;
    }
    if (Clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(Millis(5));
  }
}

bool NodeUnderTest::exited() { return WaitExit(Millis(0)).has_value(); }

NodeUnderTest::~NodeUnderTest() {
  if (!exited()) {
    step_cmd_t c;
    c.step = 0;
    c.horizon = 0;
    c.run_id = scene_.run_id;
    c.action = step_cmd_t::ACTION_STOP;
    c.attempt = 0;
    c.record = 0;
    c.ok = 0;
    c.reason = "conformance test ended";
    for (int i = 0; i < 20 && !exited(); ++i) {
      try {
        bus_->Publish(Channel(scene_.run_id, kStep), c);
      } catch (const std::exception&) {
      }
      WaitExit(Millis(100));
    }
  }
  if (impl_->pid > 0) {
    if (!exited()) {
      kill(impl_->pid, SIGKILL);
      WaitExit(Millis(5000));
    }
  } else {
    if (!WaitExit(HeartbeatTimeout(scene_) + Millis(5000))) {
      std::fprintf(stderr,
                   "[conformance] the fem_node thread neither stopped on STOP nor by its "
                   "heartbeat timeout: aborting\n");
      std::abort();
    }
    impl_->thread.join();
  }
  bus_.reset();
}

// ---------------------------------------------------------------------------------------------

Driver::Driver(NodeUnderTest* node, const Scene& scene, const LoadRecord& rec)
    : node_(node), s_(scene), rec_(rec) {
  inbox_ = node->bus().Subscribe({Ch(kStatus), Ch(kBeamModel), Ch(kBeamState)});
  if (rec.window != scene.window || rec.num_steps != scene.num_steps)
    throw std::runtime_error("the recorded loads are for another window or length");
}

std::string Driver::Ch(const char* name) const { return Channel(s_.run_id, name); }

void Driver::SendHeader(const std::string& scene_hash) {
  run_header_t h;
  h.step = -1;
  h.run_id = s_.run_id;
  h.scene_path = s_.path;
  h.scene_hash = scene_hash;
  h.scene_text = s_.text;
  h.version = ProtocolId();
  h.window = s_.window;
  h.num_steps = s_.num_steps;
  h.substeps = s_.substeps;
  node_->bus().Publish(Ch(kHeader), h);
}

void Driver::SendStep(int64_t s, int attempt, int64_t horizon) {
  step_cmd_t c;
  c.step = s;
  c.horizon = horizon < 0 ? s : horizon;
  c.run_id = s_.run_id;
  c.action = step_cmd_t::ACTION_STEP;
  c.attempt = attempt;
  c.record = 0;
  c.ok = 0;
  node_->bus().Publish(Ch(kStep), c);
}

void Driver::SendStop(bool ok, const std::string& reason) {
  step_cmd_t c;
  c.step = s_.num_steps;
  c.horizon = s_.num_steps;
  c.run_id = s_.run_id;
  c.action = step_cmd_t::ACTION_STOP;
  c.attempt = 0;
  c.record = 0;
  c.ok = ok ? 1 : 0;
  c.reason = reason;
  node_->bus().Publish(Ch(kStep), c);
}

contact_load_t Driver::Load(int64_t s) const {
  auto it = rec_.loads.find(s);
  if (it == rec_.loads.end()) throw std::runtime_error("no recorded load " + std::to_string(s));
  contact_load_t l = it->second;
  l.run_id = s_.run_id;
  return l;
}

void Driver::SendLoad(const contact_load_t& l) { node_->bus().Publish(Ch(kContactLoad), l); }

void Driver::SendRaw(const char* channel_name, const std::vector<uint8_t>& bytes) {
  node_->bus().Publish(Ch(channel_name), bytes.data(), bytes.size());
}

std::optional<Received> Driver::WaitFor(const std::function<bool(const Received&)>& pred,
                                        Millis timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {  // bounded by the deadline
    const auto left = std::chrono::duration_cast<Millis>(deadline - Clock::now());
    if (left.count() <= 0) return std::nullopt;
    auto m = inbox_->Pop(left);
    if (!m) return std::nullopt;
    Received r;
    const std::string prefix = Channel(s_.run_id, "");
    r.name = m->channel.substr(prefix.size());
    r.raw = std::move(*m);
    r.at = Clock::now();
    history_.push_back(r);
    if (pred(r)) return r;
  }
}

std::optional<Received> Driver::WaitForState(int64_t step, Millis timeout) {
  return WaitFor(
      [step](const Received& r) {
        beam_state_t b;
        return r.name == kBeamState && Decode(r.raw, &b) && b.step == step;
      },
      timeout);
}

std::optional<Received> Driver::WaitForStatus(int8_t state, Millis timeout) {
  return WaitFor(
      [state](const Received& r) {
        node_status_t st;
        return r.name == kStatus && Decode(r.raw, &st) && st.state == state;
      },
      timeout);
}

std::vector<Received> Driver::Collect(Millis d) {
  const size_t n0 = history_.size();
  WaitFor([](const Received&) { return false; }, d);
  return std::vector<Received>(history_.begin() + static_cast<std::ptrdiff_t>(n0), history_.end());
}

Driver::StartUpResult Driver::StartUp(Millis timeout) {
  StartUpResult r;
  const auto deadline = Clock::now() + timeout;
  auto next_header = Clock::now();
  bool sent_load = false, have_model = false, have_state = false;
  while (Clock::now() < deadline) {  // bounded by the deadline
    if (Clock::now() >= next_header) {
      SendHeader(s_.hash);
      ++r.headers_sent;
      if (sent_load) SendLoad(-1);  // the DEM answers every HEADER with CONTACT_LOAD -1
      next_header += Millis(100);
    }
    const auto until = std::min(next_header, deadline);
    auto got =
        WaitFor([](const Received&) { return true; },
                std::max(Millis(1), std::chrono::duration_cast<Millis>(until - Clock::now())));
    if (got) {
      if (got->name == kBeamModel) {
        beam_model_t m;
        if (!Decode(got->raw, &m)) {
          r.error = "BEAM_MODEL does not decode";
          return r;
        }
        (sent_load ? r.models_after_load : r.models_before_load).push_back(m);
        have_model = true;
      } else if (got->name == kBeamState) {
        beam_state_t b;
        if (!Decode(got->raw, &b)) {
          r.error = "BEAM_STATE does not decode";
          return r;
        }
        (sent_load ? r.states_after_load : r.states_before_load).push_back(b);
        if (b.step == 0) have_state = true;
      } else if (got->name == kStatus) {
        node_status_t st;
        if (!Decode(got->raw, &st)) {
          r.error = "STATUS does not decode";
          return r;
        }
        if (st.state == node_status_t::ERROR) {
          r.error = "the node reported ERROR: " + st.text;
          return r;
        }
        if (st.state == node_status_t::READY) {
          if (!sent_load) {
            r.ready_before_load = true;
          } else {
            r.ready = true;
            r.ready_status = st;
            return r;
          }
        }
      }
    }
    if (!sent_load && have_model && have_state) {
      SendLoad(-1);
      sent_load = true;
    }
  }
  r.error = "no READY within " + std::to_string(timeout.count()) + " ms (" +
            std::to_string(r.headers_sent) + " HEADERs sent" +
            (sent_load ? ", CONTACT_LOAD -1 sent)" : ", no BEAM_MODEL + BEAM_STATE 0 seen)");
  return r;
}

std::optional<Received> Driver::Step(int64_t s) {
  for (int attempt = 0; attempt < s_.max_tries; ++attempt) {
    if (attempt > 0) ++resends_;
    SendStep(s, attempt);
    SendLoad(s);  // serial: the DEM's result of STEP s (re-sent with every resend)
    if (auto r = WaitForState(s + 1, Millis(s_.timeout_ms))) return r;
  }
  return std::nullopt;
}

std::vector<BusMessage> Driver::Run(int64_t first, int64_t last) {
  std::vector<BusMessage> out;
  for (int64_t s = first; s < last; ++s) {
    auto r = Step(s);
    if (!r) break;
    out.push_back(r->raw);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------

std::string CheckStateShape(const beam_state_t& b, const std::string& run_id, int num_nodes,
                            bool want_prediction) {
  std::ostringstream e;
  const auto n = static_cast<size_t>(num_nodes);
  if (b.run_id != run_id) e << "run_id '" << b.run_id << "'; ";
  if (b.num_nodes != num_nodes) e << "num_nodes " << b.num_nodes << " != " << num_nodes << "; ";
  if (b.w.size() != n || b.theta.size() != n || b.w_dot.size() != n || b.theta_dot.size() != n)
    e << "array sizes; ";
  if (want_prediction ? b.num_pred != num_nodes : (b.num_pred != 0 && b.num_pred != num_nodes))
    e << "num_pred " << b.num_pred << "; ";
  for (const auto* v : {&b.w, &b.theta, &b.w_dot, &b.theta_dot, &b.w_free, &b.theta_free,
                        &b.w_dot_free, &b.theta_dot_free})
    for (double x : *v)
      if (!std::isfinite(x)) {
        e << "non-finite value; ";
        break;
      }
  // Energies: all three finite (kinetic >= 0), or all NaN (not computed: no energy guard).
  const bool none =
      std::isnan(b.kinetic_energy) && std::isnan(b.potential_energy) && std::isnan(b.load_work);
  if (!none && !(std::isfinite(b.kinetic_energy) && std::isfinite(b.potential_energy) &&
                 std::isfinite(b.load_work) && b.kinetic_energy >= 0))
    e << "energies " << b.kinetic_energy << ", " << b.potential_energy << ", " << b.load_work
      << " (all finite, kinetic >= 0, or all NaN); ";
  return e.str();
}

int MidspanNode(const beam_model_t& m) {
  if (m.x.empty()) return -1;
  const double mid = 0.5 * (m.x.front() + m.x.back());
  int best = 0;
  for (int i = 1; i < static_cast<int>(m.x.size()); ++i)
    if (std::fabs(m.x[i] - mid) < std::fabs(m.x[best] - mid)) best = i;
  return best;
}

}  // namespace gleb::conformance
