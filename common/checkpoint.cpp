#include "common/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <set>

#include "common/scene.hpp"

namespace gleb::ckpt {

namespace {

constexpr char kMagic[8] = {'G', 'L', 'E', 'B', 'C', 'K', 'P', 'T'};
constexpr char kEnd[8] = {'G', 'L', 'E', 'B', '_', 'E', 'N', 'D'};
constexpr uint32_t kFormat = 1;

std::string StepDir(const Scene& s, int64_t step) {
  return Dir(s) + "/step_" + std::to_string(step);
}

}  // namespace

std::string Dir(const Scene& s) {
  const std::filesystem::path p(s.output_file);
  return (p.parent_path() / (p.stem().string() + ".ckpt")).string();
}

std::string NodeFile(const Scene& s, int64_t step, const std::string& node) {
  return StepDir(s, step) + "/" + node + ".ckpt";
}

bool IsCheckpointStep(const Scene& s, int64_t step) {
  return s.checkpoint_every > 0 && step > 0 && step < s.num_steps && step % s.checkpoint_every == 0;
}

int64_t LastComplete(const Scene& s, const std::vector<std::string>& nodes) {
  std::error_code ec;
  std::filesystem::directory_iterator it(Dir(s), ec);
  if (ec) return -1;
  std::set<int64_t, std::greater<>> steps;
  for (const auto& e : it) {
    const std::string n = e.path().filename().string();
    if (n.rfind("step_", 0) != 0) continue;
    try {
      size_t used = 0;
      const int64_t k = std::stoll(n.substr(5), &used);
      if (used == n.size() - 5 && k > 0) steps.insert(k);
    } catch (const std::exception&) {
    }
  }
  for (int64_t k : steps) {
    bool all = true;
    for (const auto& node : nodes) {
      try {
        Reader r(s, k, node);  // the header: the same scene and step
      } catch (const std::exception&) {
        all = false;
        break;
      }
    }
    if (all) return k;
  }
  return -1;
}

void Prune(const Scene& s, int64_t step, const std::string& node) {
  std::error_code ec;
  std::filesystem::directory_iterator it(Dir(s), ec);
  if (ec) return;
  std::vector<std::filesystem::path> dirs;
  for (const auto& e : it) dirs.push_back(e.path());
  for (const auto& d : dirs) {
    const std::string n = d.filename().string();
    if (n.rfind("step_", 0) != 0) continue;
    int64_t k = 0;
    try {
      k = std::stoll(n.substr(5));
    } catch (const std::exception&) {
      continue;
    }
    if (k >= step - 2 * s.checkpoint_every) continue;
    std::filesystem::remove(d / (node + ".ckpt"), ec);
    std::filesystem::remove(d, ec);  // only once empty (fails otherwise: harmless)
  }
}

Writer::Writer(const Scene& s, int64_t step, const std::string& node)
    : path_(NodeFile(s, step, node)), node_(node) {
  Header(s, step, node);
}

Writer::Writer(InMemory, const Scene& s, int64_t step, const std::string& node)
    : path_("(in memory)"), node_(node) {
  Header(s, step, node);
}

void Writer::Header(const Scene& s, int64_t step, const std::string& node) {
  Append(kMagic, sizeof kMagic);
  Scalar("format", kFormat);
  Str("scene_hash", s.hash);
  Scalar("step", step);
  Str("node", node);
}

void Writer::Tag(const std::string& name, size_t size, size_t n) {
  const uint32_t len = static_cast<uint32_t>(name.size());
  const uint64_t sz = size, cnt = n;
  Append(&len, sizeof len);
  Append(name.data(), name.size());
  Append(&sz, sizeof sz);
  Append(&cnt, sizeof cnt);
}

void Writer::Commit() {
  const std::filesystem::path p(path_);
  std::error_code ec;
  std::filesystem::create_directories(p.parent_path(), ec);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string tmp = path_ + ".tmp";
  // The trailer: whoever reads the file knows it is whole.
  const uint64_t body = buf_.size();
  Append(kEnd, sizeof kEnd);
  Append(&body, sizeof body);
  const auto fail = [&](const std::string& what) {
    const int e = errno;
    throw std::runtime_error("checkpoint: cannot " + what + " " + tmp + ": " + std::strerror(e));
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("create");
  size_t done = 0;
  while (done < buf_.size()) {
    const ssize_t w = ::write(fd, buf_.data() + done, buf_.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      ::close(fd);
      fail("write");
    }
    done += static_cast<size_t>(w);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail("fsync");
  }
  ::close(fd);
  if (std::rename(tmp.c_str(), path_.c_str()) != 0) fail("rename");
  static std::mutex mu;
  static std::set<std::string> told;
  std::lock_guard<std::mutex> lock(mu);
  if (told.insert(node_).second)
    std::fprintf(stderr, "[%s] checkpoint %s: %.3f MB in %.1f ms (written at every %s)\n",
                 node_.c_str(), path_.c_str(), static_cast<double>(buf_.size()) / 1e6,
                 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                 "output.checkpoint_interval");
}

Reader::Reader(const Scene& s, int64_t step, const std::string& node)
    : path_(NodeFile(s, step, node)) {
  std::ifstream in(path_, std::ios::binary);
  if (!in) throw std::runtime_error("checkpoint: cannot open " + path_);
  buf_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  if (buf_.size() < 8 || std::memcmp(buf_.data(), kMagic, 8) != 0)
    Fail("not a gleb checkpoint file");
  uint64_t body = 0;
  if (buf_.size() >= 32) std::memcpy(&body, buf_.data() + buf_.size() - 8, 8);
  if (buf_.size() < 32 || body != buf_.size() - 16 ||
      std::memcmp(buf_.data() + body, kEnd, sizeof kEnd) != 0)
    Fail("truncated or damaged (no trailer of a whole file)");
  buf_.resize(body);
  CheckHeader(s, step, node);
}

Reader::Reader(InMemory, const Scene& s, int64_t step, const std::string& node,
               const std::vector<char>& bytes)
    : path_("(in memory)"), buf_(bytes) {
  if (buf_.size() < 8 || std::memcmp(buf_.data(), kMagic, 8) != 0) Fail("not a gleb checkpoint");
  CheckHeader(s, step, node);
}

void Reader::CheckHeader(const Scene& s, int64_t step, const std::string& node) {
  at_ = 8;
  if (Scalar<uint32_t>("format") != kFormat) Fail("another checkpoint format");
  const std::string h = Str("scene_hash");
  if (h != s.hash)
    Fail("written by a run of scene hash " + h + "; this scene's hash is " + s.hash +
         " (the scene changed since)");
  const int64_t k = Scalar<int64_t>("step");
  if (k != step) Fail("holds step " + std::to_string(k) + ", expected " + std::to_string(step));
  if (Str("node") != node) Fail("not " + node + "'s file");
}

size_t Reader::Tag(const std::string& name, size_t size) {
  uint32_t len = 0;
  std::memcpy(&len, Take(sizeof len), sizeof len);
  if (len > 256) Fail("damaged (a name of " + std::to_string(len) + " bytes)");
  const std::string got(Take(len), len);
  if (got != name) Fail("holds '" + got + "' where this build expects '" + name + "'");
  uint64_t sz = 0, cnt = 0;
  std::memcpy(&sz, Take(sizeof sz), sizeof sz);
  std::memcpy(&cnt, Take(sizeof cnt), sizeof cnt);
  if (sz != size) Fail("'" + name + "' has elements of " + std::to_string(sz) + " bytes");
  if (cnt > (buf_.size() - at_) / std::max<uint64_t>(sz, 1)) Fail("truncated at '" + name + "'");
  return static_cast<size_t>(cnt);
}

const char* Reader::Take(size_t bytes) {
  if (bytes > buf_.size() - at_) Fail("truncated");
  const char* p = buf_.data() + at_;
  at_ += bytes;
  return p;
}

void Reader::Done() {
  if (at_ != buf_.size())
    Fail(std::to_string(buf_.size() - at_) + " bytes left unread (another build?)");
}

void Reader::Fail(const std::string& why) const {
  throw std::runtime_error("checkpoint " + path_ + ": " + why);
}

}  // namespace gleb::ckpt
